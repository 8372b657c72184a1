// `pyre farm slurm [SCENE] -o DIR`: writes (with --submit, submits) the Slurm job chain
// for a scene (simulate, bake, render) or a sequence of VDB frames (bake, render):
// readable scripts in DIR (farm/slurm_chain.hpp), requests from a timed first frame
// (farm/frame_estimate.hpp), and how to watch the chain and resubmit what failed.
#include "cli/commands.hpp"
#include "cli_support/farm_task.hpp"
#include "cli_support/frames.hpp"
#include "farm/frame_estimate.hpp"
#include "farm/slurm_chain.hpp"
#include "pyre/core/error.hpp"
#include "pyre/core/memory_limit.hpp"
#include "pyre/core/output_file.hpp"
#include "scene/scene_file.hpp"
#include "simulate_io/simulate_output.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <cstring>
#include <memory>
#include <optional>
#include <unistd.h>

namespace fs = std::filesystem;

namespace pyre::cli {
namespace {

struct FarmOptions {
    std::string scene, dir, sequence, frames;
    int chunk = 1, throttle = 0, cpus = 2;
    std::string partition, account;
    std::optional<int> time_minutes;
    std::optional<std::uint64_t> memory_bytes;
    std::vector<std::string> sbatch_lines;
    std::string bake_args, render_args, validate_args, format = "png";
    bool validate = false, no_estimate = false, submit = false;
};

// This process's executable: the one the tasks run (the farm's nodes share its path).
std::string this_executable() {
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (ec) throw Error(ErrorKind::External, "cannot find pyre's own executable (/proc/self/exe: " + ec.message() + ")");
    return self.string();
}

// Every frame of a sequence to bake must be there before a chain is written: a missing
// one would fail only once its task runs, hours later on a farm. Names them (exit 3).
void require_sequence(const std::string& pattern, FrameRange frames) {
    std::vector<int> missing, not_vdb;
    std::error_code ec;
    for (int f = frames.first; f <= frames.last; ++f) {
        const std::string path = expand_frame(pattern, f);
        if (!fs::is_regular_file(path, ec)) {
            missing.push_back(f);
            continue;
        }
        // OpenVDB's magic number, the first 8 bytes (the bake reads the rest).
        static const unsigned char magic[8] = {0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0};
        unsigned char head[8] = {};
        std::ifstream in(path, std::ios::binary);
        in.read(reinterpret_cast<char*>(head), sizeof head);
        if (!in || std::memcmp(head, magic, sizeof head) != 0) not_vdb.push_back(f);
    }
    const int count = frames.last - frames.first + 1;
    if (!missing.empty())
        throw Error(ErrorKind::InputFile,
                    fmt::format("--sequence {}: {} of {} frame(s) of --frames {}-{} are missing or not regular files: "
                                "{} (e.g. {})",
                                pattern, missing.size(), count, frames.first, frames.last, describe_frames(missing),
                                expand_frame(pattern, missing.front())));
    if (!not_vdb.empty())
        throw Error(ErrorKind::InputFile,
                    fmt::format("--sequence {}: {} of {} frame(s) of --frames {}-{} are not OpenVDB files (no VDB "
                                "magic number at their start): {} (e.g. {})",
                                pattern, not_vdb.size(), count, frames.first, frames.last, describe_frames(not_vdb),
                                expand_frame(pattern, not_vdb.front())));
}

int minutes_for(double seconds) { return std::max(1, static_cast<int>(std::ceil(seconds / 60.0))); }

// Requests from the first frame, made for real in DIR/.estimate: memory from each
// command's estimate with a quarter more (a task's later frames may be larger), time
// three times the frames' work plus a minute for the start.
void estimate_requests(const FarmOptions& o, farm::ChainSpec& spec, const sim::Scene* scene, bool quiet) {
    const fs::path work = fs::path(spec.dir) / ".estimate";
    fs::create_directories(work);
    struct RemoveOnExit {  // also when a first frame fails
        fs::path dir;
        ~RemoveOnExit() {
            std::error_code ec;
            fs::remove_all(dir, ec);
        }
    } remove_work{work};
    // Not quiet: the commands print their memory estimates (into the log run_timed reads).
    const std::string threads = fmt::format("--threads {} ", spec.threads);
    std::string first_input;
    std::optional<double> sim_seconds;
    const int range = spec.frames.last - spec.frames.first + 1;
    if (scene) {
        const std::string scene_arg = o.scene.empty() ? std::string() : farm::shell_quote(fs::absolute(o.scene).string()) + " ";
        const farm::Measured sim = farm::run_timed(spec.pyre, threads + "simulate " + scene_arg + "-o sim --frames 1",
                                                   work.string());
        sim_seconds = sim.seconds;
        const std::uint64_t bytes = simulate_memory_bytes(*scene);
        spec.simulate.memory_bytes = bytes + bytes / 4;
        // Later frames carry more fire than the first: four times its time each.
        spec.simulate.minutes = minutes_for(sim.seconds * 4.0 * spec.frames.last + 60.0);
        spec.simulate.basis = fmt::format("frame 1 simulated in {:.2f} s (x4 a frame, {} frames, +1 min); "
                                          "memory: pyre's estimate {} + 25 %",
                                          sim.seconds, spec.frames.last, format_bytes(bytes));
        first_input = (work / "sim" / "fire.0001.vdb").string();
    } else {
        first_input = fs::absolute(expand_frame(spec.sequence, spec.frames.first)).string();
    }
    const farm::Measured bake = farm::run_timed(
        spec.pyre, threads + "bake " + farm::shell_quote(first_input) + " -o baked.vdb " + o.bake_args, work.string());
    // Frames are baked side by side when a task has as many as threads (the survey does).
    const int at_once = std::min(spec.threads, range);
    spec.bake.memory_bytes = bake.estimated_bytes * std::uint64_t(at_once) * 5 / 4;
    spec.bake.minutes = minutes_for(bake.seconds * 3.0 * (spec.chunk + 0.5 * range) + 60.0);
    spec.bake.basis = fmt::format("frame {} baked in {:.2f} s (x3, {} frame(s) a task + the survey of {}, +1 min); "
                                  "memory: pyre's estimate {} x {} at once + 25 %",
                                  spec.frames.first, bake.seconds, spec.chunk, range, format_bytes(bake.estimated_bytes),
                                  at_once);
    const farm::Measured render = farm::run_timed(
        spec.pyre, threads + "render baked.vdb -o rendered." + o.format + " " + o.render_args, work.string());
    spec.render.memory_bytes = render.estimated_bytes * 5 / 4;
    spec.render.minutes = minutes_for(render.seconds * 3.0 * (spec.chunk + 0.25 * range) + 60.0);
    spec.render.basis = fmt::format("frame {} rendered in {:.2f} s (x3, {} frame(s) a task + metering {}, +1 min); "
                                    "memory: pyre's estimate {} + 25 %",
                                    spec.frames.first, render.seconds, spec.chunk, range,
                                    format_bytes(render.estimated_bytes));
    spec.validation.memory_bytes = std::max(spec.render.memory_bytes, std::uint64_t(1) << 30);
    spec.validation.minutes = 30;
    spec.validation.basis = "not timed (POV-Ray): 30 min and 1 GiB a task; --time sets it";
    if (!quiet)
        std::fprintf(stderr, "pyre farm: first frame timed: %sbake %.2f s (about %s), render %.2f s (about %s)\n",
                     sim_seconds ? fmt::format("simulate {:.2f} s, ", *sim_seconds).c_str() : "", bake.seconds,
                     format_bytes(bake.estimated_bytes).c_str(), render.seconds,
                     format_bytes(render.estimated_bytes).c_str());
}

// A floor under every request: a process and its libraries.
void apply_overrides(const FarmOptions& o, farm::ChainSpec& spec) {
    for (farm::StageRequest* r : {&spec.simulate, &spec.bake, &spec.render, &spec.validation}) {
        if (o.no_estimate && r->basis.empty()) {
            r->memory_bytes = std::uint64_t(2) << 30;
            r->minutes = 60;
            r->basis = "not estimated (--no-estimate): 2 GiB and 60 min";
        }
        r->memory_bytes = std::max(r->memory_bytes, std::uint64_t(128) << 20);
        if (o.time_minutes) {
            r->minutes = *o.time_minutes;
            r->basis += "; time set by --time";
        }
        if (o.memory_bytes) {
            r->memory_bytes = *o.memory_bytes;
            r->basis += "; memory set by --mem-per-task";
        }
    }
}

int run_farm_slurm(const FarmOptions& o, const GlobalOptions& global) {
    const bool simulate = o.sequence.empty();
    if (!simulate && !o.scene.empty())
        throw Error(ErrorKind::InvalidArgument, "give a SCENE to simulate or --sequence frames to bake, not both");
    if (!simulate && !is_frame_pattern(o.sequence))
        throw Error(ErrorKind::InvalidArgument,
                    "--sequence '" + o.sequence + "': not a frame pattern (fire.####.vdb or fire.%04d.vdb)");
    if (!simulate && o.frames.empty())
        throw Error(ErrorKind::InvalidArgument, "--sequence needs --frames A-B");
    if (o.format != "png" && o.format != "exr")
        throw Error(ErrorKind::InvalidArgument, "--format '" + o.format + "': expected png or exr");
    std::unique_ptr<sim::Scene> scene;
    if (simulate)
        scene = std::make_unique<sim::Scene>(o.scene.empty() ? sim::default_scene() : sim::load_scene_file(o.scene));

    farm::ChainSpec spec;
    spec.pyre = this_executable();
    spec.scene = o.scene.empty() ? std::string() : fs::absolute(o.scene).string();
    spec.sequence = simulate ? std::string() : fs::absolute(o.sequence).string();
    spec.frames = o.frames.empty() ? FrameRange{1, scene->frame_count()} : parse_frame_range(o.frames);
    if (simulate && spec.frames.last > scene->frame_count())
        throw Error(ErrorKind::InvalidArgument, fmt::format("--frames {}: the scene has {} frames", o.frames,
                                                            scene->frame_count()));
    if (simulate && spec.frames.first < 1)
        throw Error(ErrorKind::InvalidArgument, "--frames " + o.frames + ": a simulation's frames start at 1");
    if (!simulate) require_sequence(o.sequence, spec.frames);
    // Only now, with the chain known to be possible: no empty job folder for a refusal.
    std::error_code ec;
    const bool existed = fs::exists(o.dir, ec);
    fs::create_directories(o.dir, ec);
    if (!fs::is_directory(o.dir, ec)) throw Error(ErrorKind::OutputFile, o.dir + ": cannot create the job directory");
    spec.dir = fs::canonical(o.dir).string();
    struct RemoveIfFailed {  // a job folder this run made and could not fill
        std::string dir;
        bool armed;
        ~RemoveIfFailed() {
            std::error_code e;
            if (armed) fs::remove_all(dir, e);
        }
    } remove_job{spec.dir, !existed};
    spec.chunk = o.chunk;
    spec.throttle = o.throttle;
    spec.threads = o.cpus;
    spec.partition = o.partition;
    spec.account = o.account;
    spec.sbatch_lines = o.sbatch_lines;
    spec.bake_args = o.bake_args;
    spec.render_args = o.render_args;
    spec.validate_args = o.validate_args;
    spec.image_extension = o.format;
    spec.validate = o.validate;
    if (!o.no_estimate) estimate_requests(o, spec, scene.get(), global.quiet);
    apply_overrides(o, spec);

    const bool rewritten = fs::exists(fs::path(spec.dir) / "farm.env", ec);
    for (const farm::ChainFile& f : farm::slurm_chain(spec))
        write_file_atomic((fs::path(spec.dir) / f.name).string(), f.text, f.executable);
    remove_job.armed = false;
    // Even with --quiet: a wrangler's edits to the scripts are gone.
    if (rewritten)
        std::fprintf(stderr,
                     "pyre farm: note: %s held a job chain: its scripts are written anew (edits to them are gone); "
                     "jobs, logs and frames are kept\n",
                     spec.dir.c_str());
    if (!global.quiet)
        std::fprintf(stderr,
                     "pyre farm: job chain in %s: %sthe survey jobs, %d bake, %d render%s task(s) of %d frame(s), "
                     "%d thread(s) each\n",
                     spec.dir.c_str(), simulate ? "one simulate job, " : "", farm::chain_tasks(spec),
                     farm::chain_tasks(spec),
                     spec.validate ? fmt::format(" and {} validate", farm::chain_tasks(spec)).c_str() : "",
                     spec.chunk, spec.threads);
    if (!o.submit) {
        std::printf("pyre farm: submit with: %s/submit.sh\n"
                    "  then watch: squeue (submit.sh prints the job ids; sacct -j JOBS where accounting is on); "
                    "logs in %s/logs/\n"
                    "  afterwards: %s/resubmit.sh submits only the tasks with frames missing or stale (pyre ... --pending)\n",
                    spec.dir.c_str(), spec.dir.c_str(), spec.dir.c_str());
        return 0;
    }
    std::fflush(stdout);
    const std::string submit = farm::shell_quote(spec.dir + "/submit.sh");
    const int status = std::system(submit.c_str());
    if (status != 0)
        throw Error(ErrorKind::External, spec.dir + "/submit.sh failed (is sbatch on the PATH and the cluster up?)");
    return 0;
}

}  // namespace

CommandRun add_farm_command(CLI::App& app, const GlobalOptions& global) {
    auto* farm = app.add_subcommand("farm", "Run pyre on a render farm's scheduler");
    farm->require_subcommand(1, 1);
    auto o = std::make_shared<FarmOptions>();
    auto* slurm = farm->add_subcommand(
        "slurm", "Write (with --submit, submit) the Slurm job chain for a scene (simulate, bake, render) or a "
                 "sequence (bake, render): readable scripts, requests from a timed first frame");
    slurm->add_option("scene", o->scene, "Scene file (TOML) to simulate; default: the embedded scene");
    slurm->add_option("-o,--output", o->dir, "Job directory: scripts, logs/, sim/, bake/, render/")->required();
    slurm->add_option("--sequence", o->sequence, "VDB frames (fire.####.vdb) to bake and render instead of simulating");
    slurm->add_option("--frames", o->frames, "Frames A-B (default: the scene's; required with --sequence)");
    slurm->add_option("--chunk", o->chunk, "Frames per array task")->check(CLI::Range(1, 1000000))->capture_default_str();
    slurm->add_option("--throttle", o->throttle, "Array tasks running at once (%N; 0: no limit)")
        ->check(CLI::NonNegativeNumber)->capture_default_str();
    slurm->add_option("--cpus", o->cpus, "CPUs per task (--cpus-per-task, pyre --threads)")
        ->check(CLI::Range(1, 1024))->capture_default_str();
    slurm->add_option("--partition", o->partition, "Slurm partition (#SBATCH --partition)");
    slurm->add_option("--account", o->account, "Slurm account (#SBATCH --account)");
    slurm->add_option("--time", o->time_minutes, "Time limit of every job in minutes (default: from the first frame)")
        ->check(CLI::Range(1, 525600));
    slurm->add_option("--mem-per-task", o->memory_bytes,
                      "Memory of every job (512MiB, 8GiB; default: pyre's estimate for the first frame)")
        ->transform(CLI::AsSizeValue(false))
        ->check(CLI::Range(1.0, 9.2e18));
    slurm->add_option("--sbatch", o->sbatch_lines, "An extra #SBATCH line for every job, e.g. --sbatch '--qos=low' "
                                                   "(repeatable)");
    slurm->add_option("--bake-args", o->bake_args, "Options added to every pyre bake (shell words)");
    slurm->add_option("--render-args", o->render_args, "Options added to every pyre render (shell words)");
    slurm->add_option("--validate-args", o->validate_args, "Options added to every pyre validate povray");
    slurm->add_option("--format", o->format, "Images: png (one metered exposure) or exr (raw)")->capture_default_str();
    slurm->add_flag("--validate", o->validate, "Also validate every baked frame against POV-Ray (an array after the bake)");
    slurm->add_flag("--no-estimate", o->no_estimate, "Do not time a first frame (2 GiB and 60 min unless given)");
    slurm->add_flag("--submit", o->submit, "Submit the chain (runs DIR/submit.sh)");
    return [o, &global]() { return run_farm_slurm(*o, global); };
}

}  // namespace pyre::cli
