// Memory refused up front: `pyre simulate` estimates what a scene needs before it
// allocates, and refuses (exit 2, both figures named) what exceeds the least of the
// available memory, the cgroup's limit and --max-memory; `bake` and `render` do the same
// for what a file makes them allocate (exit 3). The three commands' estimates are held
// to the peak resident set size of real runs at three sizes.
#include "support/scratch_dir.hpp"
#include "pyre/core/memory_limit.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "scene/scene_file.hpp"
#include "simulate_io/simulate_output.hpp"

#include <catch2/catch.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

extern char** environ;

namespace fs = std::filesystem;

namespace {

struct Run {
    int code = -1;
    std::uint64_t peak_rss_bytes = 0;
    std::string err;
};

// Runs the pyre binary with `args`. Each command reports its own peak (VmHWM, its
// address space since exec); the tests compare estimates with that, not with wait4's
// ru_maxrss, which for a spawned child starts from this test process's own peak (the
// kernel carries it across exec), and writing test volumes here raises that.
Run run_pyre(const std::vector<std::string>& args, const fs::path& err_path, bool quiet = true) {
    std::vector<std::string> all{PYRE_BINARY};
    if (quiet) all.push_back("-q");
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = 0;
    Run run;
    if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0) return run;
    posix_spawn_file_actions_destroy(&actions);
    int status = 0;
    rusage usage{};
    if (wait4(pid, &status, 0, &usage) != pid) return run;
    run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.peak_rss_bytes = std::uint64_t(usage.ru_maxrss) * 1024;  // Linux: KiB
    std::ifstream in(err_path);
    std::stringstream s;
    s << in.rdbuf();
    run.err = s.str();
    return run;
}

// The size ("106 MiB") that follows `key` in a command's report, in bytes (0 when absent).
double reported_bytes(const std::string& err, const std::string& key) {
    const std::size_t at = err.find(key);
    if (at == std::string::npos) return 0.0;
    std::istringstream in(err.substr(at + key.size()));
    double value = 0.0;
    std::string unit;
    in >> value >> unit;
    const double scale = unit == "GiB" ? 1073741824.0 : unit == "MiB" ? 1048576.0 : unit == "KiB" ? 1024.0 : 1.0;
    return value * scale;
}

// A run of `command` succeeded and `estimate_bytes` lies within 25 % of the peak it
// reports of itself; `size` names the case in the failure message.
void require_estimate_near_peak(const std::string& command, const Run& run, double estimate_bytes,
                                const std::string& size) {
    const double peak = reported_bytes(run.err, "pyre " + command + ": peak memory ");
    INFO(size << ": estimate " << estimate_bytes / 1048576.0 << " MiB, peak RSS " << peak / 1048576.0 << " MiB\n"
              << run.err);
    REQUIRE(run.code == 0);
    REQUIRE(peak > 0.0);
    CHECK(estimate_bytes <= 1.25 * peak);
    CHECK(estimate_bytes >= 0.75 * peak);
}

// The default scene at n x 2n x n velocity cells (the same 1 x 2 x 1 m box).
std::string scene_at(int n, int scalar_upres = 2) {
    std::string text(pyre::sim::default_scene_text());
    const auto put = [&](const std::string& key, const std::string& value) {
        const std::size_t p = text.find(key);
        REQUIRE(p != std::string::npos);
        text.replace(p, key.size(), value);
    };
    std::ostringstream h;
    h.precision(17);
    h << 1.0 / n;
    put("cells = [32, 64, 32]", "cells = [" + std::to_string(n) + ", " + std::to_string(2 * n) + ", " +
                                    std::to_string(n) + "]");
    put("cell_size_m = 0.03125", "cell_size_m = " + h.str());
    put("scalar_upres = 2", "scalar_upres = " + std::to_string(scalar_upres));
    return text;
}

}  // namespace

TEST_CASE("simulate's memory estimate is within 25 % of the peak RSS at three sizes", "[cli][memory]") {
    const fs::path dir = pyre::test::scratch_dir("memory_estimate");
    for (const int n : {16, 32, 48}) {
        const fs::path scene_path = dir / ("scene_" + std::to_string(n) + ".toml");
        std::ofstream(scene_path) << scene_at(n);
        const pyre::sim::Scene scene = pyre::sim::load_scene_file(scene_path.string());
        const double estimate = double(pyre::cli::simulate_memory_bytes(scene));
        const fs::path out = dir / ("out_" + std::to_string(n));
        fs::remove_all(out);
        const Run run = run_pyre({"simulate", scene_path.string(), "-o", out.string(), "--frames", "8",
                                  "--checkpoint-every", "4"},
                                 dir / "err.txt", /*quiet=*/false);
        require_estimate_near_peak("simulate", run, estimate, std::to_string(n) + " cells across");
    }
}

TEST_CASE("a scene needing more memory than allowed is exit 2 up front, naming both figures", "[cli][memory]") {
    const fs::path dir = pyre::test::scratch_dir("memory_refused");
    // --max-memory below the default scene's estimate (about 105 MiB).
    const Run small = run_pyre({"--max-memory", "50MiB", "simulate", "-o", (dir / "out").string(), "--frames", "1"},
                               dir / "err.txt");
    INFO(small.err);
    CHECK(small.code == 2);
    CHECK_THAT(small.err, Catch::Contains("(32x64x32 cells, scalar up-res 2) needs about 1") &&
                              Catch::Contains("MiB of memory, more than the 50 MiB --max-memory allows"));
    CHECK(!fs::exists(dir / "out"));  // nothing made, not even the directory
    CHECK(small.peak_rss_bytes < (std::uint64_t(100) << 20));

    // 10^9 cells need hundreds of GiB: refused by the machine's own limit at once.
    const fs::path big = dir / "big.toml";
    std::ofstream(big) << scene_at(800, 1);
    const Run huge = run_pyre({"simulate", big.string(), "-o", (dir / "out").string(), "--frames", "1"},
                              dir / "err.txt");
    INFO(huge.err);
    CHECK(huge.code == 2);
    CHECK_THAT(huge.err, Catch::Contains("(800x1600x800 cells, scalar up-res 1) needs about") &&
                             Catch::Contains("GiB of memory, more than the"));
    CHECK(huge.peak_rss_bytes < (std::uint64_t(100) << 20));

    // Enough memory: it runs.
    const Run ok = run_pyre({"--max-memory", "2GiB", "simulate", "-o", (dir / "ok").string(), "--frames", "1"},
                            dir / "err.txt");
    INFO(ok.err);
    CHECK(ok.code == 0);
}

TEST_CASE("the memory limit is the least of the system's, the cgroup's and the requested", "[unit][memory]") {
    const pyre::MemoryLimit system = pyre::MemoryLimit::of_this_process();
    REQUIRE(system.bytes > 0);  // Linux always reports MemAvailable
    const pyre::MemoryLimit asked = pyre::MemoryLimit::of_this_process(1 << 20, "--max-memory");
    CHECK(asked.bytes == (1u << 20));
    CHECK(asked.source == "--max-memory");
    // A request above the system's limit changes nothing (MemAvailable moves between
    // two reads while other processes run, so the figures are not compared).
    const pyre::MemoryLimit loose = pyre::MemoryLimit::of_this_process(~std::uint64_t(0) >> 1, "--max-memory");
    CHECK(loose.source != "--max-memory");
    CHECK(loose.bytes < (~std::uint64_t(0) >> 1));
    CHECK_THROWS_WITH(pyre::require_memory("it", 3 << 20, asked, pyre::ErrorKind::InvalidArgument),
                      Catch::Equals("it needs about 3.0 MiB of memory, more than the 1.0 MiB --max-memory allows"));
    CHECK_NOTHROW(pyre::require_memory("it", 1 << 20, asked, pyre::ErrorKind::InvalidArgument));
    CHECK(pyre::format_bytes(512) == "512 B");
    CHECK(pyre::format_bytes(std::uint64_t(448) << 30) == "448 GiB");
}

namespace {

// A few KB of file: temperature 1500 K over one active box of n^3 voxels, held as tiles.
void write_tiled_volume(const fs::path& path, int n) {
    pyre::initialize_vdb();
    auto T = openvdb::FloatGrid::create(300.0f);
    T->setName("temperature");
    T->fill(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(n - 1)), 1500.0f, true);
    T->setTransform(openvdb::math::Transform::createLinearTransform(0.01));
    auto e = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    e->setName("emission");
    e->fill(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(n - 1)), openvdb::Vec3s(1.0f), true);
    e->setTransform(openvdb::math::Transform::createLinearTransform(0.01));
    pyre::write_vdb_atomic(path.string(), {T, e}, openvdb::MetaMap());
}

}  // namespace

TEST_CASE("bake and render refuse files that would need more memory than allowed, exit 3", "[cli][memory]") {
    const fs::path dir = pyre::test::scratch_dir("memory_files");
    const fs::path tiled = dir / "tile1024.vdb";
    write_tiled_volume(tiled, 1024);
    REQUIRE(fs::file_size(tiled) < 100000);

    // bake would voxelise the tile: 2^30 voxels of 4 bytes, then emission and 8 bands.
    const Run bake = run_pyre({"--max-memory", "16GiB", "bake", tiled.string(), "-o", (dir / "out.vdb").string(), "--bands", "8"},
                              dir / "err.txt");
    INFO(bake.err);
    CHECK(bake.code == 3);
    CHECK_THAT(bake.err, Catch::Contains("tile1024.vdb: baking grid 'temperature' (1073741824 active voxels) needs "
                                         "about 50 GiB of memory, more than the"));
    CHECK(!fs::exists(dir / "out.vdb"));
    CHECK(bake.peak_rss_bytes < (std::uint64_t(200) << 20));

    // render would hold a 1024^3 lattice of 4 channels: 16 GiB.
    const Run render = run_pyre({"--max-memory", "1GiB", "render", tiled.string(), "-o",
                                 (dir / "out.exr").string(), "--width", "8", "--height", "8"},
                                dir / "err.txt");
    INFO(render.err);
    CHECK(render.code == 3);
    CHECK_THAT(render.err, Catch::Contains("tile1024.vdb: the medium's 1024x1024x1024 lattice of 4 channels (with the ") &&
                               Catch::Contains(" the caller holds) needs about 16 GiB of memory, more than the 1.0 GiB "
                                               "--max-memory allows"));
    CHECK(!fs::exists(dir / "out.exr"));
    CHECK(render.peak_rss_bytes < (std::uint64_t(200) << 20));

    // A small volume under a small limit: refused the same way; with room, both run.
    const fs::path small = dir / "tile32.vdb";
    write_tiled_volume(small, 32);
    const Run tight = run_pyre({"--max-memory", "100KiB", "bake", small.string(), "-o", (dir / "small.vdb").string()},
                               dir / "err.txt");
    INFO(tight.err);
    CHECK(tight.code == 3);
    CHECK_THAT(tight.err, Catch::Contains("(32768 active voxels) needs about") &&
                              Catch::Contains("more than the 100 KiB --max-memory allows"));
    CHECK(run_pyre({"bake", small.string(), "-o", (dir / "small.vdb").string()}, dir / "err.txt").code == 0);
    CHECK(run_pyre({"render", small.string(), "-o", (dir / "small.exr").string(), "--width", "8", "--height", "8"},
                   dir / "err.txt")
              .code == 0);
}

namespace {

// A dense fog volume: temperature 1500 K and density 1 on n^3 voxels (leaves, no tiles).
void write_fog_volume(const fs::path& path, int n) {
    pyre::initialize_vdb();
    openvdb::GridPtrVec grids;
    for (const char* name : {"temperature", "density"}) {
        auto g = openvdb::FloatGrid::create(name[0] == 't' ? 300.0f : 0.0f);
        g->setName(name);
        g->fill(openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(n - 1)), name[0] == 't' ? 1500.0f : 1.0f, true);
        g->tree().voxelizeActiveTiles();
        g->setTransform(openvdb::math::Transform::createLinearTransform(0.01));
        grids.push_back(g);
    }
    pyre::write_vdb_atomic(path.string(), openvdb::GridCPtrVec(grids.begin(), grids.end()), openvdb::MetaMap());
}

// "pyre <command>: about 106 MiB of memory at peak (estimated)", in bytes.
double reported_peak_bytes(const std::string& err, const std::string& command) {
    return reported_bytes(err, "pyre " + command + ": about ");
}

}  // namespace

TEST_CASE("bake's memory estimate is within 25 % of the peak RSS at three sizes", "[cli][memory]") {
    const fs::path dir = pyre::test::scratch_dir("memory_bake");
    for (const int n : {96, 160, 256}) {
        const fs::path in = dir / ("fog" + std::to_string(n) + ".vdb");
        write_fog_volume(in, n);
        const Run run = run_pyre({"bake", in.string(), "-o", (dir / "out.vdb").string(), "--bands", "8",
                                  "--adapt", "none"},
                                 dir / "err.txt", /*quiet=*/false);
        require_estimate_near_peak("bake", run, reported_peak_bytes(run.err, "bake"), std::to_string(n) + "^3 voxels");
        fs::remove(in);
    }
}

TEST_CASE("render's memory estimate is within 25 % of the peak RSS at three sizes", "[cli][memory]") {
    // Spectral mode from temperature: the lattice of 17 channels and the temperature
    // it is computed from, besides the process and its image.
    const fs::path dir = pyre::test::scratch_dir("memory_render");
    for (const int n : {96, 160, 256}) {
        const fs::path in = dir / ("fog" + std::to_string(n) + ".vdb");
        write_fog_volume(in, n);
        const Run run = run_pyre({"render", in.string(), "-o", (dir / "out.exr").string(), "--mode", "spectral",
                                  "--width", "256", "--height", "256"},
                                 dir / "err.txt", /*quiet=*/false);
        require_estimate_near_peak("render", run, reported_peak_bytes(run.err, "render"),
                                   std::to_string(n) + "^3 voxels");
        fs::remove(in);
    }
}

TEST_CASE("an address-space limit (ulimit -v) counts in the memory check of render and bake", "[cli][memory]") {
    // A 19 kB file of two active 512³ tiles: a 2 GiB lattice for render, 0.5 G voxels
    // to bake. Under a 1.5 GB address-space limit both are refused up front (before,
    // render blamed the file for the std::bad_alloc and bake aborted).
    pyre::initialize_vdb();
    const fs::path dir = pyre::test::scratch_dir("address_space");
    auto temperature = openvdb::FloatGrid::create(300.0f);
    temperature->setName("temperature");
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    const openvdb::CoordBBox box(openvdb::Coord(0), openvdb::Coord(511));
    temperature->tree().fill(box, 1500.0f);
    emission->tree().fill(box, openvdb::Vec3s(1.0f));
    const std::string in = (dir / "tiles.vdb").string();
    pyre::write_vdb_atomic(in, {temperature, emission}, openvdb::MetaMap());
    for (const std::string command : {"render '" + in + "' -o '" + (dir / "o.png").string() + "' --width 16 --height 16",
                                      "bake '" + in + "' -o '" + (dir / "o.vdb").string() + "'"}) {
        const std::string err = (dir / "err.txt").string();
        const int status =
            std::system(("ulimit -v 1500000; '" + std::string(PYRE_BINARY) + "' -q " + command + " 2>'" + err + "'").c_str());
        std::ifstream text(err);
        std::stringstream s;
        s << text.rdbuf();
        INFO(command << ": " << s.str());
        CHECK(WIFEXITED(status));
        CHECK(WEXITSTATUS(status) == 3);
        CHECK_THAT(s.str(), Catch::Contains("needs about") && Catch::Contains("address-space limit (ulimit -v)"));
    }
    CHECK(!fs::exists(dir / "o.png"));
    CHECK(!fs::exists(dir / "o.vdb"));
}
