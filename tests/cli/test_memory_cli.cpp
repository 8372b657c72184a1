// Memory refused up front: `pyre simulate` estimates what a scene needs before it
// allocates, and refuses (exit 2, both figures named) what exceeds the least of the
// available memory, the cgroup's limit and --max-memory. The estimate is held to the
// peak resident set size of real runs at three sizes.
#include "support/scratch_dir.hpp"
#include "pyre/core/memory_limit.hpp"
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

// Runs the pyre binary with `args` (no shell: the peak RSS is pyre's own).
Run run_pyre(const std::vector<std::string>& args, const fs::path& err_path) {
    std::vector<std::string> all{PYRE_BINARY, "-q"};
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
                                 dir / "err.txt");
        INFO(n << " cells across: estimate " << estimate / 1048576.0 << " MiB, peak RSS "
               << double(run.peak_rss_bytes) / 1048576.0 << " MiB\n" << run.err);
        REQUIRE(run.code == 0);
        CHECK(estimate <= 1.25 * double(run.peak_rss_bytes));
        CHECK(estimate >= 0.75 * double(run.peak_rss_bytes));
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
    const pyre::MemoryLimit loose = pyre::MemoryLimit::of_this_process(~std::uint64_t(0) >> 1, "--max-memory");
    CHECK(loose.bytes == system.bytes);
    CHECK(loose.source == system.source);
    CHECK_THROWS_WITH(pyre::require_memory("it", 3 << 20, asked, pyre::ErrorKind::InvalidArgument),
                      Catch::Equals("it needs about 3.0 MiB of memory, more than the 1.0 MiB --max-memory allows"));
    CHECK_NOTHROW(pyre::require_memory("it", 1 << 20, asked, pyre::ErrorKind::InvalidArgument));
    CHECK(pyre::format_bytes(512) == "512 B");
    CHECK(pyre::format_bytes(std::uint64_t(448) << 30) == "448 GiB");
}
