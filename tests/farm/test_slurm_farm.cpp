// `pyre farm slurm` on a real Slurm cluster of one node, started for the test on
// loopback (tests/farm/local_slurm.sh): the chain of an 8-frame sequence runs to the
// end, every frame is bit for bit the single-machine pipeline's (same --threads), one
// render task cancelled on purpose, one that fails at a frame and a frame replaced by
// another's image are all resubmit.sh submits again, and the frames they make are those,
// the others untouched. Written and submitted by `pyre farm slurm --submit`, with the
// validation array.
#include "support/external_tool.hpp"
#include "support/farm_fixtures.hpp"
#include "support/scratch_dir.hpp"

#include <catch2/catch.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <sys/wait.h>

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

const std::string cluster_script = std::string(PYRE_SOURCE_DIR) + "/tests/farm/local_slurm.sh";

struct Shell {
    int code;
    std::string out;
};

// `bash -c COMMAND` with the cluster's SLURM_CONF, stdout and stderr together.
Shell shell(const fs::path& cluster, const std::string& command) {
    const fs::path out = cluster.parent_path() / "shell.txt";
    const std::string line = "SLURM_CONF='" + (cluster / "slurm.conf").string() + "' PATH=\"$PATH:/usr/sbin\" bash -c '" +
                             command + "' >'" + out.string() + "' 2>&1";
    const int status = std::system(line.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text(out)};
}

// Stops the daemons the test started and removes their directory, however the test ends.
struct Cluster {
    fs::path dir;
    ~Cluster() {
        const std::string stop = "'" + cluster_script + "' stop '" + dir.string() + "'";
        if (std::system(stop.c_str()) != 0) std::fprintf(stderr, "local_slurm.sh stop failed\n");
    }
};

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Waits until none of `jobs` is pending or running; false after `timeout_s`.
bool wait_for_jobs(const fs::path& cluster, const std::string& jobs, double timeout_s) {
    const auto start = std::chrono::steady_clock::now();
    while (seconds_since(start) < timeout_s) {
        const Shell q = shell(cluster, "squeue -h -o %i -j " + jobs + " 2>/dev/null || true");
        if (q.out.find_first_not_of(" \n") == std::string::npos) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
    return false;
}

std::string frame(const fs::path& dir, int f, const char* ext) {
    char name[32];
    std::snprintf(name, sizeof name, "fire.%04d.%s", f, ext);
    return (dir / name).string();
}

// The value of `name=` in the jobs file submit.sh appends to.
std::string job_id(const std::string& jobs, const std::string& name) {
    const auto at = jobs.rfind(name + "=");
    REQUIRE(at != std::string::npos);
    const auto start = at + name.size() + 1;
    return jobs.substr(start, jobs.find_first_of(" \n", start) - start);
}

}  // namespace

TEST_CASE("a Slurm job chain gives the single-machine frames and resubmits only what was cancelled or failed", "[slurm][farm]") {
    const fs::path dir = pyre::test::scratch_dir("slurm_farm");
    Cluster cluster{dir / "cluster"};
    const std::string start = "'" + cluster_script + "' start '" + cluster.dir.string() + "' 2>'" +
                              (dir / "start.txt").string() + "'";
    const int started = std::system(start.c_str());
    const std::string why = read_text(dir / "start.txt");
    if (WIFEXITED(started) && WEXITSTATUS(started) == pyre::test::kSkipExitCode) pyre::test::skip_test(why);
    INFO(why);
    REQUIRE(started == 0);

    const std::string pyre = std::string("'") + PYRE_BINARY + "' -q --threads 1 ";
    const std::string render_args = "--width 64 --height 96", validate_args = "--width 32 --height 48";
    // The single-machine pipeline, one thread as each farm task has.
    const auto one_start = std::chrono::steady_clock::now();
    const Shell one = shell(cluster.dir, "cd '" + dir.string() + "' && " + pyre + "simulate -o one/sim --frames 1-8 && " +
                                             "mkdir -p one/bake one/render && " + pyre +
                                             "bake one/sim/fire.%04d.vdb -o one/bake/fire.%04d.vdb --frames 1-8 && " +
                                             pyre + "render one/bake/fire.%04d.vdb -o one/render/fire.%04d.png --frames 1-8 " +
                                             render_args + " && " + pyre +
                                             "validate povray one/bake/fire.%04d.vdb -o one/validate --frames 1-8 " +
                                             validate_args);
    const double one_s = seconds_since(one_start);
    INFO(one.out);
    REQUIRE(one.code == 0);

    // The chain, written and submitted by one command: one simulate job, bake, render and
    // validate arrays of 4 tasks of 2 frames, 2 at once. Render task 3 (frames 7-8) will
    // fail at frame 7: a directory holds its name.
    const fs::path job = dir / "job";
    fs::create_directories(job / "render" / "fire.0007.png" / "in the way");
    const auto chain_start = std::chrono::steady_clock::now();
    const Shell submitted = shell(cluster.dir, std::string("'") + PYRE_BINARY + "' farm slurm -o '" + job.string() +
                                                   "' --frames 1-8 --chunk 2 --throttle 2 --cpus 1 --render-args '\\''" +
                                                   render_args + "'\\'' --validate --validate-args '\\''" +
                                                   validate_args + "'\\'' --submit");
    INFO(submitted.out);
    REQUIRE(submitted.code == 0);
    CHECK_THAT(submitted.out, Catch::Contains("first frame timed") && Catch::Contains("squeue -j"));
    for (const char* script : {"simulate.sbatch", "bake-survey.sbatch", "bake.sbatch", "render-survey.sbatch",
                               "render.sbatch", "validate.sbatch", "submit.sh", "resubmit.sh"})
        REQUIRE(fs::exists(job / script));
    const std::string jobs = read_text(job / "jobs");
    const std::string sim = job_id(jobs, "simulate"), bake = job_id(jobs, "bake"), render = job_id(jobs, "render"),
                      validate = job_id(jobs, "validate");
    // Render task 1 (frames 3-4) cancelled while it waits for its bake task.
    const Shell cancelled = shell(cluster.dir, "scancel " + render + "_1");
    INFO(cancelled.out);
    REQUIRE(cancelled.code == 0);
    const bool done = wait_for_jobs(cluster.dir, sim + "," + bake + "," + render + "," + validate, 200.0);
    const double chain_s = seconds_since(chain_start);
    {
        const Shell logs = shell(cluster.dir, "tail -n 5 '" + job.string() + "'/logs/*.log; tail -n 20 '" +
                                                  cluster.dir.string() + "'/log/slurmctld.log");
        INFO(logs.out);
        REQUIRE(done);
    }
    for (int f = 1; f <= 8; ++f) {
        pyre::test::require_same_grids(frame(dir / "one/bake", f, "vdb"), frame(job / "bake", f, "vdb"));
        if (f == 3 || f == 4) {
            CHECK(!fs::exists(frame(job / "render", f, "png")));
        } else if (f == 7) {
            CHECK(fs::is_directory(frame(job / "render", f, "png")));
        } else {
            pyre::test::require_same_pixels(frame(dir / "one/render", f, "png"), frame(job / "render", f, "png"));
        }
    }

    // The surveys were made once, by their jobs, and every task read them.
    CHECK_THAT(read_text(job / "bake.survey"), Catch::Contains("adapting_white_K = "));
    CHECK_THAT(read_text(job / "render.survey"), Catch::Contains("exposure_EV = "));
    const Shell task_logs = shell(cluster.dir, "cat '" + job.string() + "'/logs/bake-*_*.log '" + job.string() +
                                                   "'/logs/render-*_*.log");
    CHECK_THAT(task_logs.out, !Catch::Contains("metering pass"));
    // Every baked frame validated against POV-Ray, a report each.
    for (int f = 1; f <= 8; ++f) {
        char report[32];
        std::snprintf(report, sizeof report, "%04d/report.txt", f);
        CHECK_THAT(read_text(job / "validate" / report), Catch::Contains("pyre:output_key"));
    }

    // The failed task's log names its frame; its other frame was made.
    const Shell failed_log = shell(cluster.dir, "cat '" + job.string() + "'/logs/render-" + render + "_3.log");
    CHECK_THAT(failed_log.out, Catch::Contains("fire.0007.png") && Catch::Contains("1 of 2 frame(s) failed: 7"));

    // Resubmission, the way cleared, and frame 5 replaced by a complete image of another
    // frame (it records frame 2's key, so pyre redoes it): render tasks 1, 2 and 3 alone.
    fs::remove_all(frame(job / "render", 7, "png"));
    fs::copy_file(frame(job / "render", 2, "png"), frame(job / "render", 5, "png"), fs::copy_options::overwrite_existing);
    std::map<int, fs::file_time_type> before;
    for (int f : {1, 2, 6, 8}) before[f] = fs::last_write_time(frame(job / "render", f, "png"));
    const auto again_start = std::chrono::steady_clock::now();
    const Shell again = shell(cluster.dir, "'" + (job / "resubmit.sh").string() + "'");
    INFO(again.out);
    REQUIRE(again.code == 0);
    CHECK_THAT(again.out, Catch::Contains("render tasks 1,2,3 again"));
    CHECK_THAT(again.out, !Catch::Contains("bake tasks") && !Catch::Contains("validate tasks"));
    const auto at = again.out.find("again: job ");
    REQUIRE(at != std::string::npos);
    const std::string again_job = again.out.substr(at + 11, again.out.find_first_of(" \n", at + 11) - at - 11);
    REQUIRE(wait_for_jobs(cluster.dir, again_job, 120.0));
    const double again_s = seconds_since(again_start);
    for (int f = 1; f <= 8; ++f) pyre::test::require_same_pixels(frame(dir / "one/render", f, "png"), frame(job / "render", f, "png"));
    for (const auto& [f, t] : before) CHECK(fs::last_write_time(frame(job / "render", f, "png")) == t);
    // Nothing left to do.
    const Shell nothing = shell(cluster.dir, "'" + (job / "resubmit.sh").string() + "'");
    CHECK_THAT(nothing.out, Catch::Contains("nothing to resubmit"));

    std::printf("slurm farm: 8-frame chain (1 simulate job, 2 survey jobs, 4 bake + 4 render + 4 validate tasks of 2 "
                "frames, 2 at once, 1 thread each; the first-frame estimate included): %.1f s on the local cluster; "
                "the same pipeline on one machine: %.1f s; overhead %.2f s a job (the difference over 15 jobs); "
                "resubmission of three render tasks: %.1f s\n",
                chain_s, one_s, (chain_s - one_s) / 15.0, again_s);
}
