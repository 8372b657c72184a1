// `pyre simulate [SCENE] -o DIR [--frames N|A-B] [--resume]`: runs the Nguyen02 fire
// solver on a scene file (default: the embedded scene) and writes DIR/fire.%04d.vdb,
// one file per frame, with the emission baked in (see simulate_output.hpp).
#include "simulate_io/checkpoint.hpp"
#include "cli/commands.hpp"
#include "cli_support/farm_task.hpp"
#include "cli/number_checks.hpp"
#include "cli_support/progress.hpp"
#include "pyre/core/error.hpp"
#include "pyre/core/output_file.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "sim/core_shape.hpp"
#include "sim/fire_solver.hpp"
#include "simulate_io/frame_grids.hpp"
#include "scene/scene_file.hpp"
#include "simulate_io/simulate_output.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>

namespace fs = std::filesystem;

namespace pyre::cli {
namespace {

struct SimulateOptions {
    std::string scene_path;  // empty: the embedded default scene
    std::string out_dir;
    std::string frames;      // "N" (first N frames) or "A-B"; empty: all
    bool resume = false;
    int checkpoint_every = -1;       // frames; -1: the scene's output.checkpoint_every_frames; 0: no checkpoints
    double checkpoint_seconds = -1;  // -1: the scene's output.checkpoint_every_s
};

// When a run writes a checkpoint: at frame boundaries, every `every_frames` frames,
// once `every_s` of wall time has passed since the last one, and after the run's last
// frame when the scene goes on (so that a run of some frames can be continued);
// never past the scene's last frame, and never at all with --checkpoint-every 0.
struct CheckpointSchedule {
    int every_frames;
    double every_s;
    bool enabled;
    bool due(int frame, int run_last, int scene_last, double seconds_since_last) const {
        if (!enabled || frame >= scene_last) return false;
        return frame == run_last || (every_frames > 0 && frame % every_frames == 0) ||
               (every_s > 0 && seconds_since_last >= every_s);
    }
};

struct FrameSpan {
    int first;
    int last;
};

// "N" means frames 1..N, "A-B" frames A..B; frames count from 1 (frame f is the
// state at t = f / fps) and the scene has frame_count() of them.
FrameSpan parse_frames(const std::string& text, int frame_count) {
    if (text.empty()) return {1, frame_count};
    const auto bad = [&](const std::string& why) {
        return Error(ErrorKind::InvalidArgument, fmt::format("--frames {}: {}", text, why));
    };
    FrameSpan span{};
    int consumed = 0;
    if (std::sscanf(text.c_str(), "%d-%d%n", &span.first, &span.last, &consumed) == 2 &&
        consumed == static_cast<int>(text.size())) {
    } else if (std::sscanf(text.c_str(), "%d%n", &span.last, &consumed) == 1 &&
               consumed == static_cast<int>(text.size())) {
        span.first = 1;
    } else {
        throw bad("expected N (the first N frames) or A-B");
    }
    if (span.first < 1 || span.last < span.first) throw bad("frames count from 1 and A must not exceed B");
    if (span.last > frame_count)
        throw bad(fmt::format("the scene has {} frames (time.duration_s x time.fps)", frame_count));
    return span;
}

// The frame's diagnostics for simulate.log (docs/simulator.md, "Diagnostics"): the
// fastest hot gas and cold air against the stability bound, and the first disc
// nozzle's blue core.
std::string describe_frame(const sim::FrameFields& fields, const sim::Scene& scene) {
    const sim::GasSpeeds speeds = sim::gas_speeds(fields, scene);
    std::string text = fmt::format("hot gas {:.3g} m/s, cold air {:.3g} m/s (bound {:.3g} m/s)", speeds.hot_max_m_per_s,
                                   speeds.cold_max_m_per_s, sim::speed_bound_m_per_s(scene));
    text += fmt::format(", flame height {:.4g} m", sim::luminous_height_m(fields, scene));
    for (const sim::FuelSource& source : scene.sources) {
        if (source.shape != sim::SourceShape::Disc) continue;
        const sim::CoreShape core = sim::core_shape(fields, scene, source);
        if (core.found)
            text += fmt::format(", core height {:.4g} m, half-angle {:.3g} deg, area {:.4g} m2", core.height_m,
                                core.half_angle_rad * 180.0 / 3.14159265358979323846, core.area_m2);
        break;
    }
    return text;
}

// DIR/simulate.log, kept whole: every line appended rewrites it atomically (a full
// disk is an error at the frame it happens, not a truncated log). A resumed run
// appends to what is there.
class RunLog {
  public:
    explicit RunLog(std::string path) : path_(std::move(path)) {
        std::ifstream in(path_, std::ios::binary);
        if (in) text_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    void append(const std::string& line) {
        text_ += line;
        write_file_atomic(path_, text_);
    }

  private:
    std::string path_;
    std::string text_;
};

void prepare_output_dir(const std::string& dir) {
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        throw Error(ErrorKind::OutputFile, fmt::format("-o {}: exists and is not a directory", dir));
    fs::create_directories(dir, ec);
    if (ec) throw Error(ErrorKind::OutputFile, fmt::format("-o {}: cannot create directory: {}", dir, ec.message()));
    // Checked before any frame: a checkpoint written at the end would fail after the run.
    const std::string checkpoints = checkpoint_dir(dir);
    if (fs::exists(checkpoints, ec) && !fs::is_directory(checkpoints, ec))
        throw Error(ErrorKind::OutputFile,
                    fmt::format("{}: exists and is not a directory; pyre simulate keeps its checkpoints there "
                                "(remove it)", checkpoints));
}

// Whether `path` is a whole frame file of frame `frame`: a regular file whose header,
// grid descriptors and offsets read (no grid decoded) and whose `pyre:frame` is `frame`.
bool whole_frame(const std::string& path, int frame) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return false;
    try {
        VdbReadOptions options;
        options.select = [](const std::vector<std::string>&) { return std::vector<std::string>(); };
        const VdbFile file = read_vdb(path, options);
        const auto recorded = file.metadata->getMetadata<openvdb::Int32Metadata>("pyre:frame");
        return recorded && recorded->value() == frame;
    } catch (const Error&) {
        return false;
    }
}

// --resume: the solver loaded from OUT's checkpoint when there is one that fits this
// scene and frame range (a fresh one when a frame before it is gone from OUT); the
// adapting white to go on with (the checkpoint's, else `adapting_white_K`).
double resume(const SimulateOptions& opt, const GlobalOptions& global, const sim::Scene& scene,
              const std::string& scene_name, const std::string& scene_toml, const FrameSpan& span, int threads,
              std::unique_ptr<sim::FireSolver>& solver, double adapting_white_K) {
    if (has_checkpoint(opt.out_dir)) {
        const CheckpointInfo info = read_checkpoint_info(opt.out_dir);
        if (info.scene_toml != scene_toml) {
            // A scene that does not even parse is damage (its checksums resealed), not
            // another scene.
            try {
                (void)sim::parse_scene(info.scene_toml, checkpoint_path(opt.out_dir));
            } catch (const Error& e) {
                throw Error(ErrorKind::InputFile,
                            fmt::format("{}: not a usable pyre checkpoint (the scene it holds is not valid: {}); the "
                                        "frames already written are valid: remove it, or run without --resume",
                                        checkpoint_path(opt.out_dir), e.what()));
            }
            throw Error(ErrorKind::InvalidArgument,
                        fmt::format("--resume: the checkpoint {} was made from a different scene than {}; "
                                    "run without --resume to start again",
                                    checkpoint_path(opt.out_dir), scene_name));
        }
        load_checkpoint_state(opt.out_dir, *solver);
        if (solver->frames_done() != info.frames_done)
            throw Error(ErrorKind::InputFile,
                        fmt::format("{}: not a usable pyre checkpoint (its header says frame {} but its state is at "
                                    "frame {}); the frames already written are valid: remove it, or run without "
                                    "--resume",
                                    checkpoint_path(opt.out_dir), info.frames_done, solver->frames_done()));
        if (info.frames_done > span.last)
            throw Error(ErrorKind::InvalidArgument,
                        fmt::format("--resume: the checkpoint is at frame {}, past the last frame asked for ({})",
                                    info.frames_done, span.last));
        // Frames before the checkpoint that are gone (deleted, lost with a disk), cut short
        // or another frame's (their structure and `pyre:frame` read, as a farm task checks
        // a frame before it skips it) cannot be made from it: the run starts again, and
        // since it is deterministic (the same --threads) the frames it writes over that
        // were whole are the ones there.
        std::vector<int> missing;
        for (int f = span.first; f <= std::min(info.frames_done, span.last); ++f)
            if (!whole_frame(frame_path(opt.out_dir, f), f)) missing.push_back(f);
        if (!missing.empty()) {
            // Even with --quiet, as for a missing checkpoint: the run starts again.
            std::fprintf(stderr,
                         "pyre simulate: warning: --resume: frame(s) %s missing from %s, cut short or not this "
                         "run's, before the checkpoint (after frame %d): starting again from frame 1\n",
                         cli::describe_frames(missing).c_str(), opt.out_dir.c_str(), info.frames_done);
            solver.reset();  // its memory back before the fresh one takes it
            solver = std::make_unique<sim::FireSolver>(scene);
            return adapting_white_K;
        }
        if (info.threads != threads && !global.quiet)
            std::fprintf(stderr,
                         "pyre simulate: note: the checkpoint was written with %d threads, this run uses %d: the "
                         "result may differ in the last bits from an uninterrupted run (use --threads %d)\n",
                         info.threads, threads, info.threads);
        if (!global.quiet)
            std::fprintf(stderr, "pyre simulate: resuming %s after frame %d\n", scene_name.c_str(), info.frames_done);
        return info.adapting_white_K;
    }
    // Even with --quiet: the run the user asked to continue starts again.
    std::fprintf(stderr, "pyre simulate: warning: --resume: no checkpoint in %s: starting again from frame 1\n",
                 checkpoint_dir(opt.out_dir).c_str());
    return adapting_white_K;
}

// What a run stopped by a numerical failure leaves: this run writes from the frame after
// its start (the checkpoint's, on --resume); a resumed run's earlier frames are the
// first run's.
std::string frames_kept(const FrameSpan& span, int start, int written) {
    const int first = std::max(span.first, start + 1);
    const int first_kept = start >= span.first ? span.first : first;
    const int last_kept = first + written - 1;
    std::string kept = last_kept >= first_kept
                           ? fmt::format("frames {}-{} are written and valid", first_kept, last_kept)
                           : std::string("no frame was written");
    if (start >= span.first) kept += fmt::format(" (up to frame {} by the run that wrote the checkpoint)", start);
    return kept;
}

int run_simulate(const SimulateOptions& opt, const GlobalOptions& global) {
    const sim::Scene scene =
        opt.scene_path.empty() ? sim::default_scene() : sim::load_scene_file(opt.scene_path);
    const std::string scene_name = opt.scene_path.empty() ? sim::kEmbeddedSceneName : opt.scene_path;
    const FrameSpan span = parse_frames(opt.frames, scene.frame_count());
    const CheckpointSchedule checkpoints{
        opt.checkpoint_every >= 0 ? opt.checkpoint_every : scene.checkpoint_every_frames,
        opt.checkpoint_seconds >= 0 ? opt.checkpoint_seconds : scene.checkpoint_every_s, opt.checkpoint_every != 0};
    const int threads = omp_get_max_threads();
    require_memory(fmt::format("scene {} ({}x{}x{} cells, scalar up-res {})", scene_name, scene.cells[0],
                               scene.cells[1], scene.cells[2], scene.scalar_upres),
                   simulate_memory_bytes(scene), memory_limit(global), ErrorKind::InvalidArgument);
    // Everything that can fail on its own first, so that a failed run leaves no empty
    // output directory behind.
    const ColourPipeline pipeline = ColourPipeline::load(global.ocio_config);
    initialize_vdb();
    auto owned_solver = std::make_unique<sim::FireSolver>(scene);
    prepare_output_dir(opt.out_dir);
    double adapting_white_K = sequence_adapting_white_K(scene);
    const std::string scene_toml = sim::scene_to_toml(scene);

    if (opt.resume)
        adapting_white_K =
            resume(opt, global, scene, scene_name, scene_toml, span, threads, owned_solver, adapting_white_K);
    sim::FireSolver& solver = *owned_solver;

    const FrameWriter writer(scene, pipeline, adapting_white_K);
    const int start = solver.frames_done();
    Progress progress(fmt::format("simulate {}", scene.name), span.last - start, global.quiet);
    const bool log_lines = !global.quiet && !progress.enabled();
    // Per-frame solver statistics (sub-steps, MGPCG iterations and residual) are always
    // appended to DIR/simulate.log, whatever the terminal shows.
    RunLog log((fs::path(opt.out_dir) / "simulate.log").string());
    log.append(fmt::format("# pyre simulate {}: frames {}-{}, from frame {}, {} threads, adapting white {:.6g} K\n",
                           scene_name, span.first, span.last, start, threads, adapting_white_K));
    int written = 0;
    const auto t0 = std::chrono::steady_clock::now();
    auto last_checkpoint = t0;
    double checkpoint_s = 0.0;  // wall time spent writing checkpoints
    try {
        while (solver.frames_done() < span.last) {
            const sim::StepStats stats = solver.advance_frame();
            const int frame = solver.frames_done();
            if (frame >= span.first) {
                writer.write(frame_path(opt.out_dir, frame), frame, solver.time_s(), frame_grids(solver.output()));
                ++written;
            }
            const auto now = std::chrono::steady_clock::now();
            if (checkpoints.due(frame, span.last, scene.frame_count(),
                                std::chrono::duration<double>(now - last_checkpoint).count())) {
                write_checkpoint(opt.out_dir, {scene_toml, adapting_white_K, frame, threads}, solver);
                last_checkpoint = std::chrono::steady_clock::now();
                const double cost_s = std::chrono::duration<double>(last_checkpoint - now).count();
                checkpoint_s += cost_s;
                log.append(fmt::format("# checkpoint after frame {} in {:.3f} s\n", frame, cost_s));
            }
            const std::string line = fmt::format(
                "frame {}/{}: {} sub-steps, MGPCG <= {} iterations (residual {:.2g}), max speed {:.3g} m/s, {}{}\n",
                frame, span.last, stats.substeps, stats.pressure_iterations_max, stats.pressure_residual_max,
                stats.max_speed_m_per_s, describe_frame(solver.fields(), scene),
                frame >= span.first ? "" : " (not written)");
            if (log_lines) std::fputs(line.c_str(), stderr);
            log.append(line);
            progress.advance();
        }
    } catch (const Error& e) {
        progress.finish();
        if (e.kind() != ErrorKind::OutputFile) log.append(fmt::format("# stopped: {}\n", e.what()));
        if (e.kind() != ErrorKind::Numerical) throw;
        throw Error(ErrorKind::Numerical, fmt::format("{}: simulation stopped: {}; {} in {}", scene_name, e.what(),
                                                      frames_kept(span, start, written), opt.out_dir));
    }
    progress.finish();
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    log.append(fmt::format("# done: {} frames in {:.1f} s, checkpoints {:.2f} s ({:.1f} %)\n", written, wall_s,
                           checkpoint_s, wall_s > 0 ? 100.0 * checkpoint_s / wall_s : 0.0));
    if (!global.quiet) {
        std::fprintf(stderr, "pyre simulate: %d frames written to %s in %.1f s (adapting white %.0f K)\n", written,
                     opt.out_dir.c_str(), wall_s, adapting_white_K);
        std::fprintf(stderr, "pyre simulate: peak memory %s (measured: VmHWM)\n",
                     format_bytes(peak_resident_bytes_of_this_process()).c_str());
    }
    return 0;
}

}  // namespace

CommandRun add_simulate_command(CLI::App& app, const GlobalOptions& global) {
    auto opt = std::make_shared<SimulateOptions>();
    auto* cmd = app.add_subcommand(
        "simulate", "Simulate fire (Nguyen, Fedkiw & Jensen 2002) and write DIR/fire.%04d.vdb with baked emission");
    cmd->add_option("scene", opt->scene_path, "Scene file (TOML, see docs/scenes.md); default: the embedded scene");
    cmd->add_option("-o,--output", opt->out_dir, "Output directory (created if missing)")->required();
    cmd->add_option("--frames", opt->frames, "N: the first N frames; A-B: frames A to B (default: all)");
    cmd->add_flag("--resume", opt->resume,
                  "Continue from the checkpoint in DIR/.checkpoint (same result as an uninterrupted run)");
    cmd->add_option("--checkpoint-every", opt->checkpoint_every,
                    "Checkpoint every N frames (0: no checkpoints at all; default: the scene's "
                    "output.checkpoint_every_frames)")
        ->check(cli::NonNegativeNumber);
    cmd->add_option("--checkpoint-seconds", opt->checkpoint_seconds,
                    "Checkpoint once this much wall time has passed since the last (0: not by time; default: the "
                    "scene's output.checkpoint_every_s, 60)")
        ->check(cli::NonNegativeNumber);
    return [opt, &global]() -> int { return run_simulate(*opt, global); };
}

}  // namespace pyre::cli
