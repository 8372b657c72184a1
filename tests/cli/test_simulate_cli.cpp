// `pyre simulate` end to end: the built binary on a tiny scene. Output files and
// their grids, --frames, --resume equal to an uninterrupted run (bitwise), errors.
#include "support/scratch_dir.hpp"
#include "pyre/core/error.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/medium/grid_medium.hpp"
#include "pyre/render/walls.hpp"
#include "scene/scene_file.hpp"
#include "simulate_io/simulate_output.hpp"

#include <catch2/catch.hpp>
#include <openvdb/tools/Interpolation.h>
#include <zlib.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <iterator>
#include <vector>

#include <sys/wait.h>

namespace fs = std::filesystem;
using Catch::Contains;

namespace {

// 4 frames of a tiny burner: 8 x 16 x 8 velocity cells, scalars at 2x, 2 bands.
constexpr const char* kTinyScene = R"(name = "tiny"
[domain]
cells = [8, 16, 8]
cell_size_m = 0.0625
scalar_upres = 2
[[source]]
shape = "disc"
centre_m = [0.25, 0.0625, 0.25]
radius_m = 0.1
speed_m_per_s = 1.0
[combustion]
flame_speed_m_per_s = 0.3
[time]
duration_s = 0.2
fps = 20
[output]
emission_bands = 2
checkpoint_every_frames = 2
checkpoint_every_s = 0
)";
constexpr int kTinyFrames = 4;

fs::path scratch(const std::string& name) { return pyre::test::scratch_dir("simulate_" + name); }

fs::path tiny_scene_file() {
    const fs::path path = scratch("scene") / "tiny.toml";
    std::ofstream(path) << kTinyScene;
    return path;
}

struct Run {
    int exit_code;
    std::string stderr_text;
};

// Runs `pyre --threads 2 -q ARGS`, capturing stderr.
Run run_pyre(const std::string& args) {
    const fs::path err = scratch("stderr") / "stderr.txt";
    // Passive OpenMP waiting: the tests share a few cores; results do not depend on it.
    const std::string cmd = std::string("OMP_WAIT_POLICY=passive '") + PYRE_BINARY + "' --threads 2 -q " + args + " 2> '" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    std::ifstream in(err);
    std::stringstream text;
    text << in.rdbuf();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

std::set<std::string> vdb_files(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".vdb") names.insert(e.path().filename().string());
    return names;
}

std::string frame_name(int f) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "fire.%04d.vdb", f);
    return buf;
}

// Exact equality of every grid (same names, transforms, active voxels and values).
template <typename GridT>
bool same_grid(const GridT& a, const GridT& b) {
    if (a.activeVoxelCount() != b.activeVoxelCount() || a.transform() != b.transform()) return false;
    auto acc = b.getConstAccessor();
    for (auto it = a.cbeginValueOn(); it; ++it)
        if (!acc.isValueOn(it.getCoord()) || !(acc.getValue(it.getCoord()) == *it)) return false;
    return true;
}

void require_same_frames(const fs::path& a, const fs::path& b) {
    const auto fa = pyre::read_vdb(a.string());
    const auto fb = pyre::read_vdb(b.string());
    REQUIRE(fa.describe_grids() == fb.describe_grids());
    for (const auto& g : fa.grids) {
        INFO(a.string() << " vs " << b.string() << ": grid " << g->getName());
        if (auto f = openvdb::GridBase::grid<openvdb::FloatGrid>(g))
            CHECK(same_grid(*f, *openvdb::GridBase::grid<openvdb::FloatGrid>(fb.find(g->getName()))));
        else if (auto v = openvdb::GridBase::grid<openvdb::Vec3SGrid>(g))
            CHECK(same_grid(*v, *openvdb::GridBase::grid<openvdb::Vec3SGrid>(fb.find(g->getName()))));
        else FAIL("unexpected grid type " << g->valueType());
    }
}

// One uninterrupted run of the tiny scene, shared by the cases below.
const fs::path& full_run() {
    static const fs::path dir = [] {
        const fs::path d = scratch("full");  // exists and is empty: that is fine
        const Run r = run_pyre("simulate '" + tiny_scene_file().string() + "' -o '" + d.string() + "'");
        INFO(r.stderr_text);
        REQUIRE(r.exit_code == 0);
        return d;
    }();
    return dir;
}

}  // namespace

TEST_CASE("simulate writes one VDB per frame with the documented grids and metadata", "[simulate][cli]") {
    const fs::path& dir = full_run();
    std::set<std::string> expected;
    for (int f = 1; f <= kTinyFrames; ++f) expected.insert(frame_name(f));
    CHECK(vdb_files(dir) == expected);  // nothing else with .vdb, checkpoints elsewhere
    CHECK(fs::exists(dir / ".checkpoint" / "state.pyrecp"));
    CHECK(vdb_files(dir / ".checkpoint").empty());
    // The per-frame solver log: one line per frame with its MGPCG iterations.
    std::ifstream log(dir / "simulate.log");
    int frame_lines = 0;
    for (std::string line; std::getline(log, line);)
        if (line.rfind("frame ", 0) == 0 && line.find("MGPCG <= ") != std::string::npos) ++frame_lines;
    CHECK(frame_lines == kTinyFrames);

    const pyre::sim::Scene scene = pyre::sim::parse_scene(kTinyScene, "tiny");
    const auto file = pyre::read_vdb((dir / frame_name(2)).string());
    for (const char* name : {"density", "temperature", "fuel", "flame", "emission", "emission_core", "vel", "velocity"}) {
        INFO("grid " << name << " in " << file.describe_grids());
        CHECK(file.find(name) != nullptr);
    }
    int bands = 0;
    for (const auto& g : file.grids) {
        const std::string& n = g->getName();
        if (n.rfind("emission_", 0) == 0 && n.size() > 11 && n.compare(n.size() - 2, 2, "nm") == 0) ++bands;
    }
    CHECK(bands == scene.emission_bands);

    // Metadata: frame, time, adapting white (1.5 x T_max_K by default), the scene itself.
    const auto& meta = *file.metadata;
    CHECK(meta.metaValue<int32_t>("pyre:frame") == 2);
    CHECK(meta.metaValue<double>("pyre:time_s") == Approx(2.0 / scene.fps).epsilon(1e-12));
    CHECK(meta.metaValue<double>("pyre:adapting_white_K") == 1.5 * scene.T_max_K);
    CHECK(pyre::cli::sequence_adapting_white_K(scene) == 1.5 * scene.T_max_K);
    const auto density = pyre::require_float_grid(file, "density");
    const double sigma_a_per_density = meta.metaValue<double>("pyre:sigma_a_per_density");
    CHECK(sigma_a_per_density > 0.0);
    const std::string scene_toml = meta.metaValue<std::string>("pyre:scene");
    CHECK(pyre::sim::scene_to_toml(pyre::sim::parse_scene(scene_toml, "meta")) == pyre::sim::scene_to_toml(scene));

    // Geometry: voxel centres at (index + 1/2) x voxel size from the domain origin.
    const auto T = pyre::require_float_grid(file, "temperature");
    const auto vel = pyre::require_vec3_grid(file, "vel");
    const double h_scalar = scene.cell_size_m / scene.scalar_upres;
    CHECK(T->voxelSize()[0] == Approx(h_scalar).epsilon(1e-9));
    CHECK(T->indexToWorld(openvdb::Coord(0, 0, 0))[1] == Approx(0.5 * h_scalar).epsilon(1e-9));
    CHECK(vel->voxelSize()[0] == Approx(scene.cell_size_m).epsilon(1e-9));
    CHECK(vel->indexToWorld(openvdb::Coord(0, 0, 0))[1] == Approx(0.5 * scene.cell_size_m).epsilon(1e-9));
    CHECK(same_grid(*vel, *pyre::require_vec3_grid(file, "velocity")));

    // Temperatures are physical, finite and in [T_air, T_max] (plus a 1 % overshoot
    // allowance for the limited advection); the burner has ignited: some gas is hot.
    constexpr double kOvershoot = 0.01;
    double T_max_seen = 0.0;
    long out_of_range = 0;
    for (auto it = T->cbeginValueOn(); it; ++it) {
        const double T_K = double(*it);
        REQUIRE(std::isfinite(T_K));
        if (T_K < scene.T_air_K * (1.0 - kOvershoot) || T_K > scene.T_max_K * (1.0 + kOvershoot)) ++out_of_range;
        T_max_seen = std::max(T_max_seen, T_K);
    }
    CHECK(out_of_range == 0);
    CHECK(T_max_seen > scene.T_ignition_K);
    // The medium is soot (the default scene has no hot-gas term), and burning gas makes
    // soot from the inception distance (rho_f/rho_h) S t_inception behind the front on:
    // hot gas further out than that absorbs and so emits (sigma_a > 0); hot gas nearer
    // the front is clear (the blue base).
    REQUIRE(scene.sigma_a_hot_gas_per_m == 0.0);
    const double inception_m =
        scene.rho_fuel_kg_per_m3 / scene.rho_hot_kg_per_m3 * scene.flame_speed_m_per_s * scene.soot_inception_time_s;
    REQUIRE(inception_m > 2.0 * h_scalar);
    const auto fuel = pyre::require_float_grid(file, "fuel");  // -phi: distance behind the front (m)
    const openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> behind(*fuel);
    auto density_acc = density->getConstAccessor();
    int far_hot = 0, far_hot_clear = 0, near_hot = 0, near_hot_clear = 0;
    for (auto it = T->cbeginValueOn(); it; ++it) {
        if (double(*it) < scene.T_ignition_K) continue;
        const double d_m = behind.wsSample(T->indexToWorld(it.getCoord()));
        const bool clear = !(double(density_acc.getValue(it.getCoord())) * sigma_a_per_density > 0.0);
        if (d_m > inception_m + 2.0 * h_scalar) {
            ++far_hot;
            far_hot_clear += clear;
        } else if (d_m > 0.0 && d_m < inception_m - 2.0 * h_scalar) {
            ++near_hot;
            near_hot_clear += clear;
        }
    }
    INFO("hot voxels beyond the inception distance " << far_hot << " (" << far_hot_clear << " clear), nearer "
                                                     << near_hot << " (" << near_hot_clear << " clear)");
    CHECK(far_hot > 0);
    CHECK(far_hot_clear == 0);
    CHECK(near_hot > 0);
    CHECK(near_hot_clear > near_hot / 2);
    // Emission is baked wherever the gas is hot: non-negative, and positive somewhere.
    const auto emission = pyre::require_vec3_grid(file, "emission");
    float emission_max = 0.0f;
    for (auto it = emission->cbeginValueOn(); it; ++it) emission_max = std::max(emission_max, (*it)[1]);
    CHECK(emission_max > 0.0f);
}

TEST_CASE("simulate records the domain box in every frame, bake keeps it and the walls stand on it",
          "[simulate][bake][cli]") {
    const fs::path& dir = full_run();
    const pyre::sim::Scene scene = pyre::sim::parse_scene(kTinyScene, "tiny");
    // [origin, origin + cells x cell size]: 8 x 16 x 8 cells of 0.0625 m from the origin.
    const openvdb::Vec3d domain_min(0.0, 0.0, 0.0), domain_max(0.5, 1.0, 0.5);
    for (int a = 0; a < 3; ++a)
        REQUIRE(scene.origin_m[a] + scene.cells[a] * scene.cell_size_m == domain_max[a]);
    const auto domain_of = [](const std::string& path) {
        const auto file = pyre::read_vdb(path);
        const auto lo = file.metadata->getMetadata<openvdb::Vec3DMetadata>(pyre::domain_min_key);
        const auto hi = file.metadata->getMetadata<openvdb::Vec3DMetadata>(pyre::domain_max_key);
        REQUIRE(lo);
        REQUIRE(hi);
        return std::make_pair(lo->value(), hi->value());
    };
    for (int f = 1; f <= kTinyFrames; ++f) {
        INFO("frame " << f);
        const auto [lo, hi] = domain_of((dir / frame_name(f)).string());
        CHECK(lo == domain_min);
        CHECK(hi == domain_max);
    }
    // pyre bake carries the file metadata through.
    const fs::path baked = scratch("domain_bake") / "baked.vdb";
    const Run bake = run_pyre("bake '" + (dir / frame_name(1)).string() + "' -o '" + baked.string() + "'");
    INFO(bake.stderr_text);
    REQUIRE(bake.exit_code == 0);
    const auto [lo, hi] = domain_of(baked.string());
    CHECK(lo == domain_min);
    CHECK(hi == domain_max);
    // The renderer reads it: at frame 1 the fire fills a fraction of the domain, and
    // the walls are the domain, not the active box.
    const pyre::GridMedium medium = pyre::GridMedium::load(baked.string(), pyre::MediumOptions{});
    REQUIRE(medium.domain_box());
    const pyre::WallRoom room = pyre::wall_room(medium);
    CHECK(room.from_domain);
    for (int a = 0; a < 3; ++a) {
        CHECK(room.box.lo[a] == domain_min[a]);
        CHECK(room.box.hi[a] == domain_max[a]);
    }
    CHECK(medium.bounds().extent().y < 0.75 * (domain_max[1] - domain_min[1]));
}

TEST_CASE("simulate --frames writes just the frames asked for, identical to the full run", "[simulate][cli]") {
    const fs::path& full = full_run();
    const fs::path dir = scratch("range");
    const Run r = run_pyre("simulate '" + tiny_scene_file().string() + "' -o '" + dir.string() + "' --frames 2-3");
    INFO(r.stderr_text);
    REQUIRE(r.exit_code == 0);
    CHECK(vdb_files(dir) == std::set<std::string>{frame_name(2), frame_name(3)});
    require_same_frames(dir / frame_name(3), full / frame_name(3));

    const fs::path first = scratch("first_n");
    REQUIRE(run_pyre("simulate '" + tiny_scene_file().string() + "' -o '" + first.string() + "' --frames 1").exit_code == 0);
    CHECK(vdb_files(first) == std::set<std::string>{frame_name(1)});
}

TEST_CASE("simulate --resume continues a stopped run to the same result, bitwise", "[simulate][cli]") {
    const fs::path& full = full_run();
    const fs::path dir = scratch("resume");
    const std::string scene = tiny_scene_file().string();
    // A run of 3 frames: checkpoints after frame 2 (every 2) and after frame 3, its last.
    REQUIRE(run_pyre("simulate '" + scene + "' -o '" + dir.string() + "' --frames 3").exit_code == 0);
    const fs::path saved = scratch("resume_saved");
    fs::copy(dir / ".checkpoint", saved / ".checkpoint", fs::copy_options::recursive);
    {
        // Continued from frame 3, not from 2 and not from the start (the log's header
        // names where a run starts; -q keeps the terminal quiet).
        const Run r = run_pyre("simulate '" + scene + "' -o '" + dir.string() + "' --resume --frames 4");
        INFO(r.stderr_text);
        REQUIRE(r.exit_code == 0);
        CHECK_THAT(r.stderr_text, !Contains("starting again"));
        std::ifstream log(dir / "simulate.log");
        const std::string log_text{std::istreambuf_iterator<char>(log), std::istreambuf_iterator<char>()};
        CHECK_THAT(log_text, Contains("frames 1-4, from frame 3,"));
        for (int f = 1; f <= kTinyFrames; ++f) require_same_frames(dir / frame_name(f), full / frame_name(f));
    }
    // As if killed while frame 4 was being written: its file incomplete (here: gone) and
    // the checkpoint still the one after frame 3.
    fs::remove(dir / frame_name(4));
    fs::remove_all(dir / ".checkpoint");
    fs::copy(saved / ".checkpoint", dir / ".checkpoint", fs::copy_options::recursive);
    const Run r = run_pyre("simulate '" + scene + "' -o '" + dir.string() + "' --resume");
    INFO(r.stderr_text);
    REQUIRE(r.exit_code == 0);
    CHECK(vdb_files(dir) == vdb_files(full));
    for (int f = 1; f <= kTinyFrames; ++f) require_same_frames(dir / frame_name(f), full / frame_name(f));
    // A frame before the checkpoint gone (deleted): the checkpoint cannot make it, so the
    // run starts again, saying so, and every frame is the uninterrupted run's.
    fs::remove(dir / frame_name(2));
    {
        const Run again = run_pyre("simulate '" + scene + "' -o '" + dir.string() + "' --resume");
        INFO(again.stderr_text);
        REQUIRE(again.exit_code == 0);
        CHECK_THAT(again.stderr_text, Contains("frame(s) 2 missing") && Contains("starting again from frame 1"));
        CHECK(vdb_files(dir) == vdb_files(full));
        for (int f = 1; f <= kTinyFrames; ++f) require_same_frames(dir / frame_name(f), full / frame_name(f));
    }
    // Cut short, or another frame's file in its place (the checkpoint is after frame 2
    // now): the same.
    fs::resize_file(dir / frame_name(1), fs::file_size(dir / frame_name(1)) / 2);
    fs::copy_file(dir / frame_name(3), dir / frame_name(2), fs::copy_options::overwrite_existing);
    {
        const Run again = run_pyre("simulate '" + scene + "' -o '" + dir.string() + "' --resume");
        INFO(again.stderr_text);
        REQUIRE(again.exit_code == 0);
        CHECK_THAT(again.stderr_text, Contains("frame(s) 1-2 missing") && Contains("starting again from frame 1"));
        for (int f = 1; f <= kTinyFrames; ++f) require_same_frames(dir / frame_name(f), full / frame_name(f));
    }
    // The log records each checkpoint's cost.
    std::ifstream log(dir / "simulate.log");
    const std::string log_text{std::istreambuf_iterator<char>(log), std::istreambuf_iterator<char>()};
    CHECK_THAT(log_text, Contains("# checkpoint after frame") && Contains("checkpoints") && Contains("%)"));

    // A checkpoint from another scene is refused, naming the checkpoint.
    const fs::path other = scratch("scene_other") / "other.toml";
    std::string text = kTinyScene;
    text.replace(text.find("flame_speed_m_per_s = 0.3"), 25, "flame_speed_m_per_s = 0.2");
    std::ofstream(other) << text;
    const Run bad = run_pyre("simulate '" + other.string() + "' -o '" + dir.string() + "' --resume");
    CHECK(bad.exit_code == 2);
    CHECK_THAT(bad.stderr_text, Contains(".checkpoint") && Contains("different scene"));
}

TEST_CASE("a damaged checkpoint is refused on --resume (exit 3, named), the frames written stay valid",
          "[simulate][cli][reliability]") {
    const std::string scene = tiny_scene_file().string();
    const fs::path dir = scratch("damaged");
    REQUIRE(run_pyre("simulate '" + scene + "' -o '" + dir.string() + "' --frames 3").exit_code == 0);
    const fs::path cp = dir / ".checkpoint" / "state.pyrecp";
    std::string good;
    {
        std::ifstream in(cp, std::ios::binary);
        good.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    const auto frame1 = fs::file_size(dir / frame_name(1));
    const auto resume_with = [&](const std::string& bytes) {
        std::ofstream(cp, std::ios::binary | std::ios::trunc) << bytes;
        return run_pyre("simulate '" + scene + "' -o '" + dir.string() + "' --resume");
    };
    const std::size_t state = good.find("\nstate\n") + 7;
    REQUIRE(state > 7);
    struct Damage {
        std::string what, bytes, message;
    };
    std::vector<Damage> damages;
    std::string flipped = good;
    flipped[state + (good.size() - state) / 2] ^= 0x10;  // one bit of the velocity or level set
    damages.push_back({"a bit flip in the state", flipped, "checksum does not match"});
    std::string header = good;
    header[header.find("flame_speed")] = 'F';  // the scene text, inside the header's checksum
    damages.push_back({"a changed scene in the header", header, "header's checksum does not match"});
    damages.push_back({"a truncated state", good.substr(0, good.size() - 100), "bytes but"});
    std::string huge = good;
    const auto at = huge.find("scene_bytes=") + 12;
    huge.replace(at, huge.find('\n', at) - at, "99999999999999");
    damages.push_back({"a scene length past the file's end", huge, "'scene_bytes' is malformed or out of range"});
    damages.push_back({"a checkpoint of the first format", "pyre-checkpoint 1\n" + good.substr(good.find('\n') + 1),
                       "older pyre"});
    // Damage with consistent sizes and checksums (as a tool that rewrites them would
    // leave): caught by the checks behind the checksums.
    const auto resealed = [&](std::string header_text, const std::string& state_bytes) {
        header_text += "state_bytes=" + std::to_string(state_bytes.size()) + "\n";
        char crc[64];
        std::snprintf(crc, sizeof crc, "state_crc32=%08lx\n",
                      ::crc32(0, reinterpret_cast<const Bytef*>(state_bytes.data()), uInt(state_bytes.size())));
        header_text += crc;
        std::snprintf(crc, sizeof crc, "header_crc32=%08lx\nstate\n",
                      ::crc32(0, reinterpret_cast<const Bytef*>(header_text.data()), uInt(header_text.size())));
        return header_text + crc + state_bytes;
    };
    const std::string good_header = good.substr(0, good.find("state_bytes="));
    const std::string good_state = good.substr(state);
    REQUIRE(resealed(good_header, good_state) == good);
    damages.push_back({"64 bytes after the state, resealed", resealed(good_header, good_state + std::string(64, '\0')),
                       "bytes follow the last field"});
    std::string hot_white = good_header;
    const auto white = hot_white.find("adapting_white_K=") + 17;
    hot_white.replace(white, hot_white.find('\n', white) - white, "0x1p+1000");
    damages.push_back({"an adapting white of 1e301 K, resealed", resealed(hot_white, good_state),
                       "'adapting_white_K' is not a temperature in [1000, 25000] K"});
    std::string later = good_header;
    const auto frames = later.find("frames_done=") + 12;
    later.replace(frames, later.find('\n', frames) - frames, "48");
    damages.push_back({"a header at frame 48 over a state at frame 3, resealed", resealed(later, good_state),
                       "its header says frame 48 but its state is at frame 3"});
    std::string bad_scene = good_header;  // a scene that no longer parses: damage, not another scene
    const auto speed = bad_scene.find("flame_speed_m_per_s = ");
    REQUIRE(speed != std::string::npos);
    bad_scene[speed + 22] = 'x';
    damages.push_back({"a scene that does not parse, resealed", resealed(bad_scene, good_state),
                       "the scene it holds is not valid"});
    std::string fast = good_state;
    const float v = 1e30f;  // finite, and faster than any fire: the first velocity sample
    std::memcpy(&fast[8 + 5 * 4 + 8 + 8], &v, sizeof v);
    damages.push_back({"a velocity of 1e30 m/s, resealed", resealed(good_header, fast),
                       "field 'vel' holds 1 values that are not finite or exceed 10000 in magnitude"});
    for (const Damage& d : damages) {
        const Run r = resume_with(d.bytes);
        INFO(d.what << ": " << r.stderr_text);
        CHECK(r.exit_code == 3);
        CHECK_THAT(r.stderr_text, Contains("state.pyrecp") && Contains(d.message) && Contains("frames already written"));
        CHECK(fs::file_size(dir / frame_name(1)) == frame1);
        CHECK(!fs::exists(dir / frame_name(4)));
    }
    // The intact checkpoint still resumes.
    const Run ok = resume_with(good);
    INFO(ok.stderr_text);
    CHECK(ok.exit_code == 0);
    CHECK(fs::exists(dir / frame_name(4)));
}

TEST_CASE("an output directory whose .checkpoint is a file is refused before any frame", "[simulate][cli][reliability]") {
    const fs::path dir = scratch("checkpoint_file");
    fs::create_directories(dir);
    std::ofstream(dir / ".checkpoint") << "not a directory";
    const Run r = run_pyre("simulate '" + tiny_scene_file().string() + "' -o '" + dir.string() + "' --frames 2");
    INFO(r.stderr_text);
    CHECK(r.exit_code == 4);
    CHECK_THAT(r.stderr_text, Contains(".checkpoint: exists and is not a directory"));
    CHECK(!fs::exists(dir / frame_name(1)));
}

TEST_CASE("bad scene files and options fail clearly, writing nothing", "[simulate][cli][errors]") {
    const fs::path dir = scratch("errors");
    const fs::path scene = dir / "typo.toml";
    std::ofstream(scene) << "[domain]\ncells = [8, 16, 8]\ncel_size_m = 0.1\n";
    Run r = run_pyre("simulate '" + scene.string() + "' -o '" + (dir / "out").string() + "'");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.stderr_text, Contains("typo.toml:3:1") && Contains("unknown scene key 'domain.cel_size_m'"));
    CHECK_FALSE(fs::exists(dir / "out"));

    std::ofstream(scene) << "[time]\nfps = -24\n";
    r = run_pyre("simulate '" + scene.string() + "' -o '" + (dir / "out").string() + "'");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.stderr_text, Contains("'time.fps' = -24 is out of range") && Contains("(0, 1000]"));

    r = run_pyre("simulate '" + (dir / "missing.toml").string() + "' -o '" + (dir / "out").string() + "'");
    CHECK(r.exit_code == 3);
    CHECK_THAT(r.stderr_text, Contains("missing.toml") && Contains("cannot open scene file"));

    std::ofstream(scene) << "name = \"unterminated\n";
    r = run_pyre("simulate '" + scene.string() + "' -o '" + (dir / "out").string() + "'");
    CHECK(r.exit_code == 3);
    CHECK_THAT(r.stderr_text, Contains("typo.toml:1:") && Contains("not a valid scene file"));

    const std::string tiny = tiny_scene_file().string();
    r = run_pyre("simulate '" + tiny + "' -o '" + (dir / "out").string() + "' --frames 2-9");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.stderr_text, Contains("--frames 2-9") && Contains("has 4 frames"));

    std::ofstream(dir / "a_file") << "x";
    r = run_pyre("simulate '" + tiny + "' -o '" + (dir / "a_file").string() + "'");
    CHECK(r.exit_code == 4);
    CHECK_THAT(r.stderr_text, Contains("a_file") && Contains("not a directory"));
    CHECK_FALSE(fs::exists(dir / "out"));
}

TEST_CASE("a CFL blow-up stops the run naming frame, field and cell, keeping the good frames",
          "[simulate][cli][errors]") {
    // Frames of 1/3 s at CFL 0.05: the 500 sub-steps a frame may take cover speeds
    // up to ~3 m/s, which the accelerating plume passes within a few frames.
    const fs::path dir = scratch("blowup");
    const fs::path scene = dir / "blowup.toml";
    std::ofstream(scene) << "[domain]\ncells = [8, 16, 8]\ncell_size_m = 0.0625\nscalar_upres = 1\n"
                            "[[source]]\nshape = \"disc\"\ncentre_m = [0.25, 0.0625, 0.25]\nradius_m = 0.1\n"
                            "[time]\nduration_s = 10\nfps = 3\ncfl = 0.05\n"
                            "[output]\nemission_bands = 0\ncheckpoint_every_frames = 0\n";
    const fs::path out = dir / "out";
    const Run r = run_pyre("simulate '" + scene.string() + "' -o '" + out.string() + "'");
    INFO(r.stderr_text);
    REQUIRE(r.exit_code == 5);
    const int good = static_cast<int>(vdb_files(out).size());
    REQUIRE(good >= 1);
    CHECK_THAT(r.stderr_text, Contains("frame " + std::to_string(good + 1)) && Contains("field '") &&
                                  Contains(" at ") && Contains("frames 1-" + std::to_string(good) + " are written"));
    for (int f = 1; f <= good; ++f) {
        const auto file = pyre::read_vdb((out / frame_name(f)).string());
        CHECK_NOTHROW(pyre::cli::require_finite(file.grids, f));
    }

}

TEST_CASE("a CFL blow-up after --resume names the frames of both runs", "[simulate][cli][errors]") {
    // Frames of 5 s: the 500 sub-steps a frame may take run out in frame 3. Frame 1 is
    // written by a first run, frame 2 by the resumed one; the message used to count
    // this run's frames from frame 1 ("frames 1-1").
    const fs::path dir = scratch("blowup_resumed");
    const fs::path scene = dir / "blowup.toml";
    std::ofstream(scene) << "[domain]\ncells = [8, 16, 8]\ncell_size_m = 0.0625\nscalar_upres = 1\n"
                            "[[source]]\nshape = \"disc\"\ncentre_m = [0.25, 0.0625, 0.25]\nradius_m = 0.1\n"
                            "[combustion]\neddy_diffusivity_m2_per_s = 0\n"  // no mixing: the plume speeds up unchecked
                            "[time]\nduration_s = 40\nfps = 0.2\n[output]\nemission_bands = 0\n";
    const fs::path out = dir / "out";
    REQUIRE(run_pyre("simulate '" + scene.string() + "' -o '" + out.string() + "' --frames 1").exit_code == 0);
    const Run r = run_pyre("simulate '" + scene.string() + "' -o '" + out.string() + "' --resume");
    INFO(r.stderr_text);
    REQUIRE(r.exit_code == 5);
    CHECK_THAT(r.stderr_text,
               Contains("in frame 3") &&
                   Contains("frames 1-2 are written and valid (up to frame 1 by the run that wrote the checkpoint)"));
    CHECK(vdb_files(out).size() == 2);
}

TEST_CASE("a NaN stops with the frame, grid and voxel named", "[simulate][errors]") {
    pyre::initialize_vdb();
    auto T = openvdb::FloatGrid::create(300.0f);
    T->setName("temperature");
    T->tree().setValue(openvdb::Coord(1, 2, 3), 1500.0f);
    CHECK_NOTHROW(pyre::cli::require_finite({T}, 7));
    T->tree().setValue(openvdb::Coord(4, 5, 6), std::nanf(""));
    CHECK_THROWS_WITH(pyre::cli::require_finite({T}, 7),
                      Contains("frame 7") && Contains("'temperature'") && Contains("(4, 5, 6)"));
    auto vel = openvdb::Vec3SGrid::create();
    vel->setName("vel");
    vel->tree().setValue(openvdb::Coord(0, 9, 0), openvdb::Vec3s(0.0f, INFINITY, 0.0f));
    try {
        pyre::cli::require_finite({vel}, 3);
        FAIL("no error");
    } catch (const pyre::Error& e) {
        CHECK(e.kind() == pyre::ErrorKind::Numerical);
        CHECK_THAT(e.what(), Contains("frame 3") && Contains("'vel'") && Contains("(0, 9, 0)"));
    }
}
