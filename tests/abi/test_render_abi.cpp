// The plugin's C ABI: a host that only dlopen()s the library renders the same image as
// the C++ API; errors come back as codes with messages.
#include "support/scratch_dir.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/pyre.h"
#include "pyre/render/render.hpp"

#include <catch2/catch.hpp>
#include <openvdb/io/Stream.h>
#include <dlfcn.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using namespace pyre;

namespace {
fs::path scratch(const std::string& name) { return pyre::test::scratch_dir("abi_" + name); }

// A small fire-like blob: emission and density on a 24³ lattice, 2 cm voxels.
std::string write_blob(const fs::path& dir) {
    initialize_vdb();
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    const auto xform = openvdb::math::Transform::createLinearTransform(0.02);
    emission->setTransform(xform);
    density->setTransform(xform->copy());
    for (int x = 0; x < 24; ++x)
        for (int y = 0; y < 24; ++y)
            for (int z = 0; z < 24; ++z) {
                const double r2 = ((x - 12) * (x - 12) + (y - 10) * (y - 10) + (z - 12) * (z - 12)) / 100.0;
                if (r2 >= 1.0) continue;
                const float g = float(1.0 - r2);
                density->tree().setValue(openvdb::Coord(x, y, z), 8.0f * g);
                emission->tree().setValue(openvdb::Coord(x, y, z), openvdb::Vec3s(6 * g * g, 3 * g, g));
            }
    const std::string path = (dir / "blob.vdb").string();
    write_vdb_atomic(path, {emission, density}, openvdb::MetaMap());
    return path;
}
}  // namespace

TEST_CASE("a dlopen host renders the C++ API's image through the C ABI", "[render][abi]") {
    const fs::path dir = scratch("host");
    const std::string vdb = write_blob(dir);
    const int W = 48, H = 40;
    const Vec3 eye(0.5, 0.4, 1.2), look(0.23, 0.2, 0.23), up(0, 1, 0);
    const double fov = 35.0;
    const std::string out = (dir / "host.raw").string();
    char cmd[2048];
    std::snprintf(cmd, sizeof cmd, "'%s' '%s' '%s' %d %d %.17g %.17g %.17g %.17g %.17g %.17g %g %g %g %g '%s'",
                  PYRE_HOST_BINARY, PYRE_PLUGIN_PATH, vdb.c_str(), W, H, eye.x, eye.y, eye.z,
                  look.x, look.y, look.z, up.x, up.y, up.z, fov, out.c_str());
    REQUIRE(std::system(cmd) == 0);
    std::ifstream in(out, std::ios::binary);
    int header[3];
    in.read(reinterpret_cast<char*>(header), sizeof header);
    REQUIRE(header[0] == W);
    REQUIRE(header[1] == H);
    REQUIRE(header[2] == 3);
    std::vector<float> host(static_cast<std::size_t>(W) * H * 3);
    in.read(reinterpret_cast<char*>(host.data()), static_cast<std::streamsize>(host.size() * sizeof(float)));
    REQUIRE(in);

    const GridMedium medium = GridMedium::load(vdb, MediumOptions{});
    const Image cpp = render(medium, Camera(eye, look, up, fov, W, H), RenderSettings{});
    double peak = 0.0, worst = 0.0;
    for (float v : cpp.pixels) peak = std::max(peak, double(v));
    REQUIRE(peak > 0.0);
    for (std::size_t k = 0; k < host.size(); ++k)
        worst = std::max(worst, std::abs(double(host[k]) - double(cpp.pixels[k])));
    // Same core, same rays up to the host's own camera arithmetic.
    CHECK(worst <= 1e-5 * peak);
}

TEST_CASE("the C ABI reports errors as codes and messages", "[render][abi]") {
    void* lib = dlopen(PYRE_PLUGIN_PATH, RTLD_NOW | RTLD_LOCAL);
    REQUIRE(lib != nullptr);
    auto entry = reinterpret_cast<pyre_plugin_api_fn>(dlsym(lib, "pyre_plugin_api"));
    REQUIRE(entry != nullptr);
    CHECK(entry(0) == nullptr);
    CHECK(entry(PYRE_ABI_VERSION_2 + 1) == nullptr);
    const pyre_api2* api = pyre_api2_from(entry(PYRE_ABI_VERSION_2));
    REQUIRE(api != nullptr);
    CHECK(api->abi_version == PYRE_ABI_VERSION_2);
    CHECK(api->struct_size == sizeof(pyre_api2));
    CHECK(pyre_api2_from(entry(PYRE_ABI_VERSION_1)) == nullptr);
    // Only the entry point is exported: the core's C++ symbols stay hidden.
    CHECK(dlsym(lib, "_ZN4pyre10GridMedium4loadERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEERKNS_13MediumOptionsE") == nullptr);

    const fs::path dir = scratch("errors");
    pyre_volume* volume = reinterpret_cast<pyre_volume*>(0x1);
    pyre_volume_info2 info{};
    info.struct_size = sizeof info;
    char error[256];
    CHECK(api->create((dir / "missing.vdb").c_str(), nullptr, &volume, &info, error, sizeof error) ==
          PYRE_ERROR_INPUT_FILE);
    CHECK(volume == nullptr);
    CHECK(std::string(error).find("no such file") != std::string::npos);

    const std::string vdb = write_blob(dir);
    pyre_options2 opt{};
    opt.struct_size = sizeof opt;
    opt.emission_grid = "flames";
    CHECK(api->create(vdb.c_str(), &opt, &volume, &info, error, sizeof error) == PYRE_ERROR_INPUT_FILE);
    CHECK(std::string(error).find("'flames'") != std::string::npos);
    opt = pyre_options2{};
    opt.struct_size = sizeof opt;
    opt.mode = 7;
    CHECK(api->create(vdb.c_str(), &opt, &volume, &info, error, sizeof error) == PYRE_ERROR_INVALID_ARGUMENT);
    CHECK(std::string(error).find("pyre_options2.mode 7") != std::string::npos);
    opt.mode = PYRE_MODE_RGB;
    opt.struct_size = sizeof opt + 8;  // a newer host's struct: refused, not half read
    CHECK(api->create(vdb.c_str(), &opt, &volume, &info, error, sizeof error) == PYRE_ERROR_VERSION);
    CHECK(std::string(error).find("pyre_options2.struct_size") != std::string::npos);

    REQUIRE(api->create(vdb.c_str(), nullptr, &volume, &info, error, sizeof error) == PYRE_OK);
    CHECK(info.channel_count == 4);
    CHECK(std::string(info.channel_names[0]) == "sigma_a");
    CHECK(api->channel_index(volume, "emission.g") == 2);
    CHECK(api->channel_index(volume, "temperature") == -1);
    CHECK(info.auto_step_m == Approx(0.01));
    CHECK(info.bounds_min[0] == Approx(0.06 - 0.01));  // first active voxel x = 3, widened ½ voxel

    // Sampling agrees with the C++ medium; batched equals single.
    const GridMedium medium = GridMedium::load(vdb, MediumOptions{});
    const double p[3] = {0.23, 0.2, 0.25};
    float v[4], w[4];
    REQUIRE(api->sample(volume, p, v) == PYRE_OK);
    medium.sample(Vec3(p[0], p[1], p[2]), w);
    for (int c = 0; c < 4; ++c) CHECK(v[c] == w[c]);
    const double pts[6] = {0.23, 0.2, 0.25, 5.0, 5.0, 5.0};
    float vals[2];
    REQUIRE(api->sample_batch(volume, 0, 2, pts, vals) == PYRE_OK);
    CHECK(vals[0] == v[0]);
    CHECK(vals[1] == 0.0f);
    CHECK(api->sample_batch(volume, 9, 2, pts, vals) == PYRE_ERROR_INVALID_ARGUMENT);
    CHECK(std::string(api->last_error()).find("channel 9") != std::string::npos);
    float lo, hi;
    const double blo[3] = {0.0, 0.0, 0.0}, bhi[3] = {0.5, 0.5, 0.5};
    REQUIRE(api->value_range(volume, 0, blo, bhi, &lo, &hi) == PYRE_OK);
    CHECK(lo == 0.0f);
    CHECK(hi == Approx(8.0f).epsilon(0.02));

    // Ray extents: majorants bound σa along the ray; a non-unit direction scales t.
    const double o[3] = {-1.0, 0.2, 0.24}, d[3] = {2.0, 0.0, 0.0};
    pyre_interval iv[8];
    size_t n = 0;
    REQUIRE(api->ray_extents(volume, o, d, 0.0, 1e9, iv, 8, &n) == PYRE_OK);
    REQUIRE(n >= 1);
    for (size_t k = 0; k < n; ++k) {
        for (double t = iv[k].t0; t < iv[k].t1; t += 0.001) {
            const double q[3] = {o[0] + t * d[0], o[1], o[2]};
            float s[4];
            api->sample(volume, q, s);
            REQUIRE(s[0] <= iv[k].max_sigma_a);
        }
    }
    float L[3], T;
    const double zero[3] = {0, 0, 0};
    CHECK(api->integrate(volume, o, zero, 0.0, 1e9, 1.0, L, &T) == PYRE_ERROR_INVALID_ARGUMENT);
    REQUIRE(api->integrate(volume, o, d, 0.0, 1e9, 1.0, L, &T) == PYRE_OK);
    CHECK(L[0] > 0.0f);
    CHECK(T < 1.0f);
    api->destroy(volume);
    dlclose(lib);
}

namespace {
const pyre_api* plugin_table(uint32_t version) {
    void* lib = dlopen(PYRE_PLUGIN_PATH, RTLD_NOW | RTLD_LOCAL);  // kept open for the process
    REQUIRE(lib != nullptr);
    auto entry = reinterpret_cast<pyre_plugin_api_fn>(dlsym(lib, "pyre_plugin_api"));
    REQUIRE(entry != nullptr);
    return entry(version);
}
}  // namespace

TEST_CASE("version 1's table stays callable unchanged and answers as version 2 does", "[render][abi]") {
    const pyre_api* v1 = plugin_table(PYRE_ABI_VERSION_1);
    const pyre_api2* v2 = pyre_api2_from(plugin_table(PYRE_ABI_VERSION_2));
    REQUIRE(v1 != nullptr);
    REQUIRE(v2 != nullptr);
    CHECK(v1->abi_version == PYRE_ABI_VERSION_1);
    CHECK(v1->struct_size == sizeof(pyre_api));
    CHECK(std::string(v1->plugin_version) == v2->plugin_version);

    const std::string vdb = write_blob(scratch("v1"));
    pyre_options o1{};
    o1.struct_size = sizeof o1;
    o1.quadrature = PYRE_QUADRATURE_EQ5;
    o1.step_m = 0.004;
    pyre_options2 o2{};
    o2.struct_size = sizeof o2;
    o2.quadrature = PYRE_QUADRATURE_EQ5;
    o2.step_m = 0.004;
    pyre_volume *a = nullptr, *b = nullptr;
    pyre_volume_info i1;
    pyre_volume_info2 i2{};
    i2.struct_size = sizeof i2;
    char error[256];
    REQUIRE(v1->create(vdb.c_str(), &o1, &a, &i1, error, sizeof error) == PYRE_OK);
    REQUIRE(v2->create(vdb.c_str(), &o2, &b, &i2, error, sizeof error) == PYRE_OK);
    CHECK(i1.channel_count == i2.channel_count);
    CHECK(i1.step_m == 0.004);
    CHECK(i2.step_m == 0.004);
    for (int k = 0; k < 3; ++k) {
        CHECK(i1.bounds_min[k] == i2.bounds_min[k]);
        CHECK(i1.bounds_max[k] == i2.bounds_max[k]);
    }
    // The same rays, bitwise.
    for (int r = 0; r < 16; ++r) {
        const double o[3] = {-1.0, 0.1 + 0.02 * r, 0.2 + 0.01 * r}, d[3] = {1.0, 0.01 * (r - 8), 0.02};
        float L1[3], L2[3], T1, T2;
        REQUIRE(v1->integrate(a, o, d, 0.0, 1e9, 0.5, L1, &T1) == PYRE_OK);
        REQUIRE(v2->integrate(b, o, d, 0.0, 1e9, 0.5, L2, &T2) == PYRE_OK);
        CHECK(T1 == T2);
        for (int c = 0; c < 3; ++c) CHECK(L1[c] == L2[c]);
    }
    v1->destroy(a);
    v2->destroy(b);
}

TEST_CASE("version 2's create writes no field beyond the host's struct_size", "[render][abi]") {
    const pyre_api2* api = pyre_api2_from(plugin_table(PYRE_ABI_VERSION_2));
    REQUIRE(api != nullptr);
    const std::string vdb = write_blob(scratch("short_info"));
    // An older host's info that ends after channel_count: the rest must stay untouched.
    pyre_volume_info2 info;
    std::memset(&info, 0xAB, sizeof info);
    info.struct_size = uint32_t(offsetof(pyre_volume_info2, bounds_min));
    pyre_volume* volume = nullptr;
    char error[256];
    REQUIRE(api->create(vdb.c_str(), nullptr, &volume, &info, error, sizeof error) == PYRE_OK);
    CHECK(info.channel_count == 4);
    const unsigned char* bytes = reinterpret_cast<const unsigned char*>(&info);
    std::size_t touched = 0;
    for (std::size_t k = offsetof(pyre_volume_info2, bounds_min); k < sizeof info; ++k) touched += bytes[k] != 0xAB;
    CHECK(touched == 0);
    api->destroy(volume);
    info.struct_size = 0;
    CHECK(api->create(vdb.c_str(), nullptr, &volume, &info, error, sizeof error) == PYRE_ERROR_VERSION);
    CHECK(std::string(error).find("pyre_volume_info2.struct_size") != std::string::npos);
}

TEST_CASE("create runs on several threads at once, each volume answering alike", "[render][abi]") {
    const pyre_api2* api = pyre_api2_from(plugin_table(PYRE_ABI_VERSION_2));
    REQUIRE(api != nullptr);
    const std::string vdb = write_blob(scratch("threads"));
    constexpr int kThreads = 4;
    std::vector<pyre_volume*> volumes(kThreads, nullptr);
    std::vector<int32_t> status(kThreads, -1);
    std::vector<std::array<float, 4>> answer(kThreads);
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t)
        threads.emplace_back([&, t] {
            pyre_options2 opt{};
            opt.struct_size = sizeof opt;
            pyre_volume_info2 info{};
            info.struct_size = sizeof info;
            char error[256];
            status[std::size_t(t)] = api->create(vdb.c_str(), &opt, &volumes[std::size_t(t)], &info, error, sizeof error);
            if (status[std::size_t(t)] != PYRE_OK) return;
            const double o[3] = {-1.0, 0.2, 0.24}, d[3] = {1.0, 0.0, 0.0};
            std::array<float, 4>& out = answer[std::size_t(t)];
            status[std::size_t(t)] = api->integrate(volumes[std::size_t(t)], o, d, 0.0, 1e9, 1.0, out.data(), &out[3]);
        });
    for (std::thread& t : threads) t.join();
    for (int t = 0; t < kThreads; ++t) {
        CHECK(status[std::size_t(t)] == PYRE_OK);
        CHECK(answer[std::size_t(t)] == answer[0]);
        api->destroy(volumes[std::size_t(t)]);
    }
    CHECK(answer[0][0] > 0.0f);
}

TEST_CASE("libpyre.so reads VDB files through pyre's own decoder, without OpenVDB", "[render][abi]") {
    // The plugin names no OpenVDB library among its dependencies.
    const fs::path dir = scratch("one_reader");
    const std::string listing = (dir / "dynamic.txt").string();
    REQUIRE(std::system(("readelf -d '" + std::string(PYRE_PLUGIN_PATH) + "' > '" + listing + "'").c_str()) == 0);
    std::ifstream dynamic(listing);
    const std::string needed((std::istreambuf_iterator<char>(dynamic)), std::istreambuf_iterator<char>());
    REQUIRE(needed.find("(NEEDED)") != std::string::npos);
    CHECK(needed.find("libopenvdb") == std::string::npos);

    // Grids on two lattices (density at twice the emission's voxel size, offset by half
    // a voxel): the plugin resamples them as OpenVDB's reader does.
    initialize_vdb();
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    emission->setTransform(openvdb::math::Transform::createLinearTransform(0.02));
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    auto coarse = openvdb::math::Transform::createLinearTransform(0.04);
    coarse->postTranslate(openvdb::Vec3d(0.01, 0.0, -0.01));
    density->setTransform(coarse);
    for (int x = 0; x < 24; ++x)
        for (int y = 0; y < 24; ++y)
            for (int z = 0; z < 24; ++z) {
                const float g = float((x + 1) * (24 - x) * (y + 1) * (24 - y)) / 20000.0f;
                emission->tree().setValue(openvdb::Coord(x, y, z), openvdb::Vec3s(g, 0.5f * g, 0.2f * g));
                density->tree().setValue(openvdb::Coord(x / 2, y / 2, z / 2), 4.0f * g);
            }
    const std::string mixed = (dir / "mixed.vdb").string();
    write_vdb_atomic(mixed, {emission, density}, openvdb::MetaMap());

    void* lib = dlopen(PYRE_PLUGIN_PATH, RTLD_NOW | RTLD_LOCAL);
    REQUIRE(lib != nullptr);
    auto entry = reinterpret_cast<pyre_plugin_api_fn>(dlsym(lib, "pyre_plugin_api"));
    REQUIRE(entry != nullptr);
    const pyre_api2* api = pyre_api2_from(entry(PYRE_ABI_VERSION_2));
    REQUIRE(api != nullptr);
    pyre_volume* volume = nullptr;
    pyre_volume_info2 info{};
    info.struct_size = sizeof info;
    char error[512] = "";
    REQUIRE(api->create(mixed.c_str(), nullptr, &volume, &info, error, sizeof error) == PYRE_OK);
    const GridMedium reference = read_medium_openvdb(mixed, MediumOptions{});
    const DenseLattice& L = reference.lattice();
    CHECK(info.bounds_min[0] == Approx(L.world_origin.x - 0.5 * L.voxel_size_m));
    CHECK(info.bounds_max[1] == Approx(L.world_origin.y + (L.ny - 0.5) * L.voxel_size_m));
    double worst = 0.0, peak = 0.0;
    for (int k = 0; k < 200; ++k) {
        const double p[3] = {0.01 + 0.0023 * k, 0.02 + 0.0021 * k, 0.47 - 0.0022 * k};
        float got[4];
        REQUIRE(api->sample(volume, p, got) == PYRE_OK);
        float want[4];
        reference.sample(Vec3(p[0], p[1], p[2]), want);
        for (int c = 0; c < 4; ++c) {
            peak = std::max(peak, double(std::abs(want[c])));
            worst = std::max(worst, double(std::abs(got[c] - want[c])));
        }
    }
    api->destroy(volume);
    REQUIRE(peak > 0.0);
    CHECK(worst == 0.0);

    // A file written to a stream: refused with the reason (pyre render reads it through OpenVDB).
    const std::string stream_path = (dir / "stream.vdb").string();
    {
        std::ofstream os(stream_path, std::ios::binary);
        openvdb::io::Stream(os).write({emission});
    }
    volume = reinterpret_cast<pyre_volume*>(0x1);
    CHECK(api->create(stream_path.c_str(), nullptr, &volume, &info, error, sizeof error) == PYRE_ERROR_INPUT_FILE);
    CHECK(volume == nullptr);
    CHECK(std::string(error).find(stream_path) != std::string::npos);
    CHECK(std::string(error).find("written to a stream") != std::string::npos);
    dlclose(lib);
}

TEST_CASE("integrate_batch gives every ray integrate's bits, on any thread count, and fails whole on a bad ray",
          "[render][abi]") {
    const pyre_api2* api = pyre_api2_from(plugin_table(PYRE_ABI_VERSION_2));
    REQUIRE(api != nullptr);
    REQUIRE(api->struct_size >= offsetof(pyre_api2, integrate_batch) + sizeof api->integrate_batch);
    REQUIRE(api->integrate_batch != nullptr);
    const fs::path dir = scratch("batch");
    const std::string vdb = write_blob(dir);
    pyre_options2 opt{};
    opt.struct_size = sizeof opt;
    pyre_volume_info2 info{};
    info.struct_size = sizeof info;
    pyre_volume* volume = nullptr;
    char error[512] = "";
    REQUIRE(api->create(vdb.c_str(), &opt, &volume, &info, error, sizeof error) == PYRE_OK);
    const std::size_t ne = std::size_t(info.channel_count - 1);
    // A fan of rays from one eye through the blob, some missing it, with jitters.
    const std::size_t n = 1000;
    std::vector<double> origins(3 * n), directions(3 * n), jitters(n);
    for (std::size_t k = 0; k < n; ++k) {
        origins[3 * k] = 0.5, origins[3 * k + 1] = 0.4, origins[3 * k + 2] = 1.2;
        directions[3 * k] = -0.6 + 0.6 * double(k % 40) / 39.0;
        directions[3 * k + 1] = -0.5 + 0.5 * double(k / 40) / 24.0;
        directions[3 * k + 2] = -2.0;  // not unit: t in its units
        jitters[k] = 0.05 + 0.95 * double((k * 7919) % 1000) / 1000.0;
    }
    std::vector<float> single(ne * n), single_T(n);
    for (std::size_t k = 0; k < n; ++k)
        REQUIRE(api->integrate(volume, &origins[3 * k], &directions[3 * k], 0.0, 1e30, jitters[k], &single[ne * k],
                               &single_T[k]) == PYRE_OK);
    double lit = 0.0;
    for (float v : single) lit += double(v);
    CHECK(lit > 0.0);
    for (const int32_t threads : {1, 2, 0}) {
        std::vector<float> batch(ne * n, -1.0f), batch_T(n, -1.0f);
        REQUIRE(api->integrate_batch(volume, n, origins.data(), directions.data(), 0.0, 1e30, jitters.data(), threads,
                                     batch.data(), batch_T.data()) == PYRE_OK);
        INFO("threads " << threads);
        CHECK(batch == single);
        CHECK(batch_T == single_T);
    }
    // Without jitters: integrate's jitter 1; without transmittances: radiance only.
    std::vector<float> plain(ne * n), one(ne);
    REQUIRE(api->integrate_batch(volume, n, origins.data(), directions.data(), 0.0, 1e30, nullptr, 0, plain.data(),
                                 nullptr) == PYRE_OK);
    REQUIRE(api->integrate(volume, &origins[3 * 123], &directions[3 * 123], 0.0, 1e30, 1.0, one.data(), nullptr) ==
            PYRE_OK);
    for (std::size_t c = 0; c < ne; ++c) CHECK(plain[ne * 123 + c] == one[c]);
    // A bad ray anywhere: the whole call fails, naming it, and writes nothing.
    std::vector<float> untouched(ne * n, -7.0f);
    directions[3 * 500] = directions[3 * 500 + 1] = directions[3 * 500 + 2] = 0.0;
    CHECK(api->integrate_batch(volume, n, origins.data(), directions.data(), 0.0, 1e30, jitters.data(), 0,
                               untouched.data(), nullptr) == PYRE_ERROR_INVALID_ARGUMENT);
    CHECK(std::string(api->last_error()).find("ray 500") != std::string::npos);
    CHECK(untouched == std::vector<float>(ne * n, -7.0f));
    directions[3 * 500 + 2] = -1.0;
    jitters[9] = 0.0;
    CHECK(api->integrate_batch(volume, n, origins.data(), directions.data(), 0.0, 1e30, jitters.data(), 0,
                               untouched.data(), nullptr) == PYRE_ERROR_INVALID_ARGUMENT);
    CHECK(std::string(api->last_error()).find("ray 9: jitter") != std::string::npos);
    CHECK(api->integrate_batch(volume, n, nullptr, directions.data(), 0.0, 1e30, nullptr, 0, untouched.data(),
                               nullptr) == PYRE_ERROR_INVALID_ARGUMENT);
    CHECK(api->integrate_batch(volume, 0, nullptr, nullptr, 0.0, 1e30, nullptr, 0, nullptr, nullptr) == PYRE_OK);
    api->destroy(volume);
}

TEST_CASE("a host chooses the layout through pyre_options2.layout, learns it from the info, and gets the same answers",
          "[render][abi]") {
    const pyre_api2* api = pyre_api2_from(plugin_table(PYRE_ABI_VERSION_2));
    REQUIRE(api != nullptr);
    const fs::path dir = scratch("layout");
    const std::string vdb = write_blob(dir);
    std::vector<float> first;
    for (const int32_t layout : {PYRE_LAYOUT_DENSE, PYRE_LAYOUT_SPARSE, PYRE_LAYOUT_AUTO}) {
        INFO("layout " << layout);
        pyre_options2 opt{};
        opt.struct_size = sizeof opt;
        opt.layout = layout;
        pyre_volume_info2 info{};
        info.struct_size = sizeof info;
        pyre_volume* volume = nullptr;
        char error[512] = "";
        REQUIRE(api->create(vdb.c_str(), &opt, &volume, &info, error, sizeof error) == PYRE_OK);
        // The blob nearly fills its box: auto keeps it dense.
        CHECK(info.layout == (layout == PYRE_LAYOUT_SPARSE ? PYRE_LAYOUT_SPARSE : PYRE_LAYOUT_DENSE));
        std::vector<float> L;
        for (int k = 0; k < 200; ++k) {
            const double origin[3] = {0.5, 0.4, 1.2};
            const double direction[3] = {-0.6 + 0.006 * k, -0.5 + 0.0025 * k, -2.0};
            float radiance[3], transmittance = 0.0f;
            REQUIRE(api->integrate(volume, origin, direction, 0.0, 10.0, 1.0, radiance, &transmittance) == PYRE_OK);
            L.insert(L.end(), {radiance[0], radiance[1], radiance[2], transmittance});
        }
        if (first.empty()) first = L;
        CHECK(std::memcmp(L.data(), first.data(), L.size() * sizeof(float)) == 0);
        api->destroy(volume);
    }
    pyre_options2 bad{};
    bad.struct_size = sizeof bad;
    bad.layout = 7;
    pyre_volume_info2 info{};
    info.struct_size = sizeof info;
    pyre_volume* volume = nullptr;
    char error[512] = "";
    CHECK(api->create(vdb.c_str(), &bad, &volume, &info, error, sizeof error) == PYRE_ERROR_INVALID_ARGUMENT);
    CHECK_THAT(std::string(error), Catch::Contains("layout 7"));
}
