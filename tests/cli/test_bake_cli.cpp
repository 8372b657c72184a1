// `pyre bake` as a user runs it: the built binary (no install, no --ocio, no $OCIO),
// plain VDBs, frame sequences, and every bad input we know of with its exit code,
// its message and no output file left behind.
#include "support/scratch_dir.hpp"
#include "support/bake_fixtures.hpp"
#include "pyre/colour/colour.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/colour/spectrum.hpp"

#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <unistd.h>
#include <fstream>
#include <limits>
#include <sstream>

namespace fs = std::filesystem;
using namespace pyre;

namespace {
constexpr double locus_xy_tol = 2e-4;  // the baker's acceptance threshold
constexpr double locus_xy_ours = 2e-5; // what the table achieves

struct Run {
    int code;
    std::string err;
};

fs::path scratch(const std::string& name) { return pyre::test::scratch_dir("bake_cli_" + name); }

// Runs `pyre ARGS` in `dir` with $OCIO unset (unless `env` sets it); captures stderr.
Run run_pyre(const fs::path& dir, const std::string& args, const std::string& env = "env -u OCIO") {
    const fs::path err = dir / ".stderr";
    const std::string cmd = "cd '" + dir.string() + "' && " + env + " '" + PYRE_BINARY + "' " + args +
                            " >/dev/null 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    std::ifstream in(err);
    std::stringstream s;
    s << in.rdbuf();
    fs::remove(err);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, s.str()};
}

// Names of the files in `dir` (the fixture inputs plus whatever pyre left).
std::vector<std::string> listing(const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

void write_volume(const fs::path& path, float T, float density = 1.0f, int n = 8) {
    auto t = test::make_uniform("temperature", n, 0.1, T);
    auto d = test::make_uniform("density", n, 0.1, density);
    write_vdb_atomic(path.string(), {t, d}, openvdb::MetaMap());
}

// Checks a failing run: exit code, message fragments, and no new file in `dir`.
void check_fails(const fs::path& dir, const std::string& args, int code,
                 const std::vector<std::string>& fragments, const std::string& env = "env -u OCIO") {
    const auto before = listing(dir);
    const Run r = run_pyre(dir, args, env);
    INFO("pyre " << args << "\nstderr: " << r.err);
    CHECK(r.code == code);
    for (const auto& f : fragments) CHECK_THAT(r.err, Catch::Contains(f));
    CHECK(listing(dir) == before);
}
}  // namespace

TEST_CASE("pyre bake: plain uniform volumes land on the Planckian locus", "[bake][cli]") {
    const fs::path dir = scratch("locus");
    for (float T : {1000.0f, 1850.0f, 3000.0f, 5500.0f}) {
        INFO("T = " << T << " K");
        const fs::path in = dir / "uniform.vdb", out = dir / "baked.vdb";
        write_volume(in, T, 0.5f);
        const Run r = run_pyre(dir, "bake uniform.vdb -o baked.vdb --adapt none --colorspace CIE-XYZ-D65 -q");
        INFO(r.err);
        REQUIRE(r.code == 0);
        const VdbFile file = read_vdb(out.string());
        // Every input grid kept, emission added.
        CHECK(file.find("temperature"));
        CHECK(file.find("density"));
        const auto e = require_vec3_grid(file, "emission");
        const openvdb::Vec3s v = e->tree().getValue(openvdb::Coord(4, 4, 4));
        const Chromaticity xy = chromaticity({v[0], v[1], v[2]});
        const Chromaticity locus = chromaticity(blackbody_xyz(T));
        CHECK(std::abs(xy.x - locus.x) < locus_xy_ours);
        CHECK(std::abs(xy.y - locus.y) < locus_xy_ours);
        CHECK(std::abs(xy.x - locus.x) < locus_xy_tol);
        CHECK(v[1] == Approx(0.5 * blackbody_xyz(T).Y).epsilon(2e-5));
        CHECK(file.metadata->metaValue<std::string>("pyre:emission_colour_space") == "CIE-XYZ-D65");
        CHECK(file.metadata->metaValue<std::string>("pyre:ocio_config") == "pyre built-in config");
        CHECK(file.metadata->metaValue<std::string>("pyre:version").size() > 0);
        fs::remove(out);
    }
}

TEST_CASE("pyre bake: sequences share one auto adapting white, grids and metadata kept",
          "[bake][cli]") {
    const fs::path dir = scratch("sequence");
    const float temps[3] = {1400.0f, 1700.0f, 2100.0f};
    for (int f = 1; f <= 3; ++f) {
        auto t = test::make_uniform("temperature", 8, 0.1, temps[f - 1] / 1000.0f);  // Blender units
        auto vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
        vel->setName("vel");
        vel->tree().setValueOn(openvdb::Coord(1, 2, 3), openvdb::Vec3s(1, 2, 3));
        openvdb::MetaMap meta;
        meta.insertMeta("studio:shot", openvdb::StringMetadata("sh010"));
        char name[32];
        std::snprintf(name, sizeof name, "fire.%04d.vdb", f);
        write_vdb_atomic((dir / name).string(), {t, vel}, meta);
    }
    const Run r = run_pyre(dir, "bake fire.####.vdb -o baked.%04d.vdb --frames 1-3 --temperature-scale 1000 "
                            "--bands 8 -q");
    INFO(r.err);
    REQUIRE(r.code == 0);
    double white = -1.0;
    for (int f = 1; f <= 3; ++f) {
        char name[32];
        std::snprintf(name, sizeof name, "baked.%04d.vdb", f);
        const VdbFile file = read_vdb((dir / name).string());
        CHECK(file.metadata->metaValue<std::string>("studio:shot") == "sh010");
        CHECK(require_vec3_grid(file, "vel")->tree().getValue(openvdb::Coord(1, 2, 3)) == openvdb::Vec3s(1, 2, 3));
        CHECK(file.find("emission_405nm"));
        CHECK(file.find("emission_755nm"));
        const double w = file.metadata->metaValue<double>("pyre:adapting_white_K");
        if (white < 0) white = w;
        CHECK(w == white);  // one white for the whole sequence
    }
    // Between the coolest and hottest frame, pulled towards the brightest.
    CHECK(white > 1700.0);
    CHECK(white < 2100.0);
}

TEST_CASE("pyre bake: bad inputs give their error and leave no output", "[bake][cli][errors]") {
    const fs::path dir = scratch("errors");
    write_volume(dir / "good.vdb", 1500.0f);

    check_fails(dir, "bake missing.vdb -o out.vdb", 3, {"missing.vdb", "no such file"});

    { std::ofstream(dir / "text.vdb") << "this is not a VDB file at all"; }
    check_fails(dir, "bake text.vdb -o out.vdb", 3, {"text.vdb", "not an OpenVDB file"});

    fs::copy_file(dir / "good.vdb", dir / "cut.vdb");
    fs::resize_file(dir / "cut.vdb", fs::file_size(dir / "good.vdb") / 2);
    check_fails(dir, "bake cut.vdb -o out.vdb", 3, {"cut.vdb", "truncated or corrupt"});

    {
        auto d = test::make_uniform("density", 4, 0.1, 1.0f);
        auto smoke = test::make_uniform("heat", 4, 0.1, 1.0f);
        write_vdb_atomic((dir / "notemp.vdb").string(), {d, smoke}, openvdb::MetaMap());
    }
    check_fails(dir, "bake notemp.vdb -o out.vdb", 3,
                {"notemp.vdb", "no temperature grid 'temperature'", "density (float)", "heat (float)"});
    check_fails(dir, "bake notemp.vdb -o out.vdb --temperature-grid temp", 3, {"'temp'"});

    {
        auto t = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
        t->setName("temperature");
        t->tree().setValueOn(openvdb::Coord(0), openvdb::Vec3s(1500.0f));
        write_vdb_atomic((dir / "vectemp.vdb").string(), {t}, openvdb::MetaMap());
    }
    check_fails(dir, "bake vectemp.vdb -o out.vdb", 3, {"vectemp.vdb", "'temperature'", "vec3s", "expected float"});
    check_fails(dir, "bake good.vdb -o out.vdb --density-grid smoke", 3, {"no grid named 'smoke'"});

    {
        auto t = test::make_uniform("temperature", 8, 0.1, 1500.0f);
        t->tree().setValue(openvdb::Coord(0, 0, 0), std::numeric_limits<float>::quiet_NaN());
        t->tree().setValue(openvdb::Coord(0, 0, 1), std::numeric_limits<float>::quiet_NaN());
        t->tree().setValue(openvdb::Coord(0, 1, 0), std::numeric_limits<float>::infinity());
        t->tree().setValue(openvdb::Coord(1, 0, 0), -300.0f);
        write_vdb_atomic((dir / "nan.vdb").string(), {t}, openvdb::MetaMap());
    }
    check_fails(dir, "bake nan.vdb -o out.vdb", 5, {"nan.vdb", "2 NaN, 1 Inf, 1 negative", "--invalid-temperatures"});
    check_fails(dir, "bake nan.vdb -o out.vdb --adapt none", 5,
                {"nan.vdb", "'temperature'", "2 NaN, 1 Inf, 1 negative", "first at voxel (0, 0, 0)",
                 "--invalid-temperatures zero"});

    check_fails(dir, "bake good.vdb -o out.vdb --colorspace Rec.2020-typo", 2,
                {"--colorspace", "Rec.2020-typo", "'ACEScg'", "'Linear Rec.709 (sRGB)'"});
    check_fails(dir, "bake good.vdb -o out.vdb --adapt warm", 2, {"--adapt", "warm"});
    // Options that used to be accepted silently, or refused with the wrong code.
    check_fails(dir, "bake good.vdb -o out.exr", 2, {"out.exr", "must end in .vdb"});
    check_fails(dir, "bake good.vdb -o out.vdb --normalise 0", 2, {"--normalise 0", "omit the option"});
    check_fails(dir, "bake good.vdb -o out.vdb --sigma-a-per-density nan", 2, {"--sigma-a-per-density", "finite"});
    check_fails(dir, "bake good.vdb -o out.vdb --temperature-scale nan", 2, {"--temperature-scale", "finite"});
    check_fails(dir, "bake good.vdb -o out.vdb --exposure inf", 2, {"--exposure", "finite"});

    check_fails(dir, "--ocio missing.ocio bake good.vdb -o out.vdb", 6, {"missing.ocio"});
    { std::ofstream(dir / "broken.ocio") << "ocio_profile_version: 2\ncolorspaces: [ {name: \n"; }
    check_fails(dir, "bake good.vdb -o out.vdb --ocio broken.ocio", 6, {"broken.ocio"});
    check_fails(dir, "bake good.vdb -o out.vdb", 6, {"broken.ocio"}, "env OCIO=broken.ocio");

    check_fails(dir, "bake good.vdb -o nodir/out.vdb", 4, {"nodir", "does not exist"});

    const auto size = fs::file_size(dir / "good.vdb");
    const auto mtime = fs::last_write_time(dir / "good.vdb");
    check_fails(dir, "bake good.vdb -o ./good.vdb", 4, {"good.vdb", "equals the input"});
    CHECK(fs::file_size(dir / "good.vdb") == size);
    CHECK(fs::last_write_time(dir / "good.vdb") == mtime);

    // A frame range with one missing frame writes nothing.
    fs::copy_file(dir / "good.vdb", dir / "f.0001.vdb");
    check_fails(dir, "bake f.####.vdb -o g.####.vdb --frames 1-2", 3, {"f.0002.vdb", "no such file"});
    check_fails(dir, "bake f.####.vdb -o g.vdb --frames 1-2", 2, {"frame pattern"});
}

TEST_CASE("pyre bake: $OCIO and --ocio select the config", "[bake][cli]") {
    const fs::path dir = scratch("ocio");
    write_volume(dir / "in.vdb", 1500.0f);
    const std::string config = std::string(PYRE_SOURCE_DIR) + "/ocio/config.ocio";
    Run r = run_pyre(dir, "bake in.vdb -o a.vdb -q", "env OCIO='" + config + "'");
    REQUIRE(r.code == 0);
    CHECK(read_vdb((dir / "a.vdb").string()).metadata->metaValue<std::string>("pyre:ocio_config") == config);
    r = run_pyre(dir, "--ocio '" + config + "' bake in.vdb -o b.vdb -q");
    REQUIRE(r.code == 0);
    CHECK(read_vdb((dir / "b.vdb").string()).metadata->metaValue<std::string>("pyre:ocio_config") == config);
}
