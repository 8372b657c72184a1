// `pyre validate povray IN.vdb`: the marcher against POV-Ray on the same volume and
// camera; `pyre validate scene NAME -o OUT.vdb`: the procedural validation volumes.
#include "cli/commands.hpp"
#include "cli/farm_options.hpp"
#include "cli/number_checks.hpp"
#include "cli/enum_option.hpp"
#include "validation/povray/synthetic_volume.hpp"
#include "validation/povray/validation.hpp"
#include "cli/view_options.hpp"
#include "pyre/core/error.hpp"
#include "pyre/core/output_file.hpp"
#include "pyre/core/version.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/medium/grid_medium.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

namespace fs = std::filesystem;

namespace pyre::cli {

namespace {

struct ValidatePovrayOptions {
    std::string input, frames;
    std::string output_dir = "validate-povray";
    FarmTaskOptions farm;
    povray::ViewOptions view;
    povray::ValidationOptions validation;
    std::optional<double> sigma_a_per_density;
};

struct SceneOptions {
    std::string output;
    povray::SyntheticSpec spec;
};

// Each frame's directory holds report.txt, written last: the output key, the verdict
// and the judged error. A frame is complete when its report is.
constexpr const char* kReportName = "report.txt";

std::string report_path(const std::string& dir) { return (fs::path(dir) / kReportName).string(); }

// The report's `NAME VALUE` line, or none.
std::optional<std::string> report_field(const std::string& dir, const std::string& name) {
    std::ifstream in(report_path(dir));
    std::string line;
    while (std::getline(in, line))
        if (line.rfind(name + " ", 0) == 0) return line.substr(name.size() + 1);
    return std::nullopt;
}

// One frame validated into `frame.output` (a directory); returns whether it passed.
bool validate_frame(const FramePaths& frame, const ValidatePovrayOptions& o, const std::string& key,
                    const GlobalOptions& global) {
    MediumOptions medium_options;
    medium_options.sigma_a_per_density_per_m = o.sigma_a_per_density;
    const GridMedium medium = load_medium(frame.input, medium_options);
    const Camera camera = o.view.camera_for(medium.bounds());
    std::error_code ec;
    fs::create_directories(frame.output, ec);
    if (!fs::is_directory(frame.output, ec))
        throw Error(ErrorKind::OutputFile, frame.output + ": cannot create the output directory");

    povray::ValidationOptions v = o.validation;
    v.output_dir = frame.output;
    v.source = frame.input;
    const povray::ValidationReport r = povray::validate_against_povray(medium, camera, v);
    write_file_atomic(report_path(frame.output),
                      fmt::format("{} {}\nresult {}\nsource {}\nmean_relative_error_percent {:.9g}\n"
                                  "tolerance_percent {:.9g}\nstep_voxels {:.9g}\n",
                                  kOutputKeyName, key, r.passed ? "PASS" : "FAIL", frame.input,
                                  100.0 * r.judged.metrics.mean_relative, v.tolerance_percent, r.judged.step_voxels));

    if (!global.quiet) {
        const auto& l = medium.lattice();
        std::printf("pyre validate povray: %s, %d x %d x %d voxels, %d x %d pixels\n", frame.input.c_str(), l.nx,
                    l.ny, l.nz, camera.width(), camera.height());
        std::printf("  POV-Ray: method 2, %d intervals x %d samples, step <= %.3g voxel: %.2f s wall "
                    "(export %.2f s)\n",
                    v.pov.intervals, r.scene.samples, r.scene.max_step_voxels, r.povray_s, r.export_s);
        std::printf("  %-14s %14s %14s %10s %12s\n", "pyre step/vox", "mean rel err", "max rel err", "PSNR dB",
                    "pyre time s");
        auto row = [](const povray::StepResult& s) {
            std::printf("  %-14g %13.4f%% %13.4f%% %10.2f %12.3f\n", s.step_voxels, 100.0 * s.metrics.mean_relative,
                        100.0 * s.metrics.max_relative, s.metrics.psnr_db, s.render_s);
        };
        bool judged_in_sweep = false;
        for (const auto& s : r.sweep) {
            row(s);
            judged_in_sweep = judged_in_sweep || s.step_voxels == r.judged.step_voxels;
        }
        if (!judged_in_sweep) row(r.judged);
        std::printf("  lit pixels (> 1%% of peak): %zu; peak %.4g\n", r.judged.metrics.lit_pixels,
                    r.judged.metrics.peak);
        std::printf("  at step %g voxel: mean relative error %.4f%% %s tolerance %g%%: %s\n", r.judged.step_voxels,
                    100.0 * r.judged.metrics.mean_relative, r.passed ? "<=" : ">", v.tolerance_percent,
                    r.passed ? "PASS" : "FAIL");
        std::printf("  images: %s %s %s %s\n", r.pyre_image.c_str(), r.povray_image.c_str(), r.error_image.c_str(),
                    r.plot_image.c_str());
    }
    return r.passed;
}

// A frame pattern's frames each get a directory: -o itself when it is a pattern, else
// DIR/NNNN.
std::string frame_output_dirs(const ValidatePovrayOptions& o) {
    if (!is_frame_pattern(o.input) || is_frame_pattern(o.output_dir)) return o.output_dir;
    return (fs::path(o.output_dir) / "####").string();
}

int run_validate_povray(const ValidatePovrayOptions& o, const GlobalOptions& global, const CLI::App& cmd) {
    const FarmPlan plan = plan_farm_frames(o.input, frame_output_dirs(o), o.frames, o.farm);
    const std::string options = options_fingerprint(cmd, {"input", "--output"});
    InputHashes inputs;
    // A frame's key: the options and its input (one file is never skipped).
    const auto key_of = [&](const FramePaths& f) {
        if (!plan.pattern) return std::string("none (one file)");
        OutputKey key;
        key.add("command", "validate povray").add("version", version_string()).add("options", options);
        return key.add("input", inputs.of(f.input)).hex();
    };
    std::vector<std::string> keys;
    for (const FramePaths& f : plan.task) keys.push_back(key_of(f));
    const std::vector<bool> todo = frames_to_do(
        plan, keys, o.farm, [](const std::string& dir) { return report_field(dir, kOutputKeyName); },
        "validate povray", global.quiet);
    if (o.farm.pending) {
        std::vector<int> frames;
        for (std::size_t i = 0; i < plan.task.size(); ++i)
            if (todo[i]) frames.push_back(plan.task[i].frame);
        return print_pending(plan, frames);
    }
    FrameFailures failures("validate povray", plan);
    std::vector<int> failed_validation;
    for (std::size_t i = 0; i < plan.task.size(); ++i) {
        const FramePaths& frame = plan.task[i];
        failures.attempt(frame.frame, [&] {
            const bool passed = todo[i] ? validate_frame(frame, o, keys[i], global)
                                        : report_field(frame.output, "result") == std::optional<std::string>("PASS");
            if (!passed) failed_validation.push_back(frame.frame);
        });
    }
    if (const int code = failures.exit_code(plan.task.size())) return code;
    if (failed_validation.empty()) return 0;
    if (plan.pattern)
        std::fprintf(stderr, "pyre validate povray: %zu of %zu frame(s) above tolerance: %s (reports in %s)\n",
                     failed_validation.size(), plan.task.size(), describe_frames(failed_validation).c_str(),
                     o.output_dir.c_str());
    return 7;
}

// What `validate scene` holds at its peak: the process (56 MiB) and the grids, about 16
// bytes a voxel (measured: 316 MB at 256^3, 78 MB at 128^3).
std::uint64_t synthetic_scene_bytes(int size) {
    return (std::uint64_t(56) << 20) + std::uint64_t(16) * std::uint64_t(size) * std::uint64_t(size) * std::uint64_t(size);
}

int run_make_scene(const SceneOptions& o, const GlobalOptions& global) {
    const povray::SyntheticSpec& spec = o.spec;
    require_memory(fmt::format("validate scene: a {0}^3 {1} volume (--size {0})", spec.size,
                               name_of(povray::kSyntheticKindNames, spec.kind)),
                   synthetic_scene_bytes(spec.size), memory_limit(global), ErrorKind::InvalidArgument);
    const VdbFile file = povray::make_synthetic_volume(spec);
    openvdb::GridCPtrVec grids(file.grids.begin(), file.grids.end());
    write_vdb_atomic(o.output, grids, *file.metadata);
    if (!global.quiet)
        std::printf("pyre validate scene: %s, %d^3 voxels, sigma_a_per_density %g /m -> %s\n", name_of(povray::kSyntheticKindNames, spec.kind),
                    spec.size, spec.sigma_a_per_density, o.output.c_str());
    return 0;
}

}  // namespace

CommandRun add_validate_command(CLI::App& app, const GlobalOptions& global) {
    auto* val = app.add_subcommand("validate", "Validate the marcher against an independent renderer");
    val->require_subcommand(1, 1);

    auto po = std::make_shared<ValidatePovrayOptions>();
    auto* pov = val->add_subcommand(
        "povray", "Render IN.vdb with POV-Ray 3.7 media and with pyre's marcher; report mean/max relative "
                  "error over lit pixels and PSNR; exit 7 above --tolerance");
    pov->add_option("input", po->input,
                    "Input VDB with `emission` (vec3s) and optional `density`, or a frame pattern (fire.####.vdb)")
        ->required();
    pov->add_option("-o,--output", po->output_dir,
                    "Output directory for both images, error.png, error_vs_step.png, report.txt and the POV-Ray "
                    "scene (default validate-povray); for a frame pattern, a directory pattern, else DIR/NNNN "
                    "per frame");
    pov->add_option("--frames", po->frames, "Frame range A-B for frame patterns");
    add_farm_options(pov, po->farm);
    po->view.add_to(pov);
    pov->add_option("--tolerance", po->validation.tolerance_percent,
                    "Largest mean relative error accepted, percent (default 0.5)")
        ->check(CLI::Range(0.0, 100.0));
    pov->add_option("--step-voxels", po->validation.step_voxels,
                    "pyre's step judged against the tolerance, in voxels (default 0.5, pyre render's)")
        ->check(cli::PositiveNumber);
    pov->add_option("--sweep-voxels", po->validation.sweep_voxels,
                    "Steps in voxels for the error plot (default 2,1,0.5,0.25)")
        ->delimiter(',');
    pov->add_option("--sigma-a-per-density", po->sigma_a_per_density,
                    "Absorption per unit density, 1/m (default: the file's pyre:sigma_a_per_density, else 1)");
    pov->add_option("--pov-samples", po->validation.pov.samples,
                    "POV-Ray samples per interval, at most 100 (default: keep its step <= 0.3 voxel)")
        ->check(CLI::Range(0, 100));

    auto so = std::make_shared<SceneOptions>();
    auto* scene = val->add_subcommand("scene", "Write a procedural validation volume (scenes/validation/)");
    scene->add_option("name", so->spec.kind, "smooth-fire, turbulent-fire, voxel-noise or constant")
        ->required()
        ->transform(cli::enum_names(povray::kSyntheticKindNames));
    scene->add_option("-o,--output", so->output, "Output VDB file")->required();
    scene->add_option("--size", so->spec.size, "Voxels per axis (default 48)")->check(CLI::Range(2, 1024));
    scene->add_option("--sigma-a-per-density", so->spec.sigma_a_per_density,
                      "Stored as pyre:sigma_a_per_density, 1/m (default 3)")
        ->check(cli::NonNegativeNumber);
    scene->add_option("--seed", so->spec.seed, "voxel-noise's random seed (default 1)");

    return [val, pov, po, so, &global]() -> int {
        if (pov->parsed()) return run_validate_povray(*po, global, *pov);
        return run_make_scene(*so, global);
    };
}

}  // namespace pyre::cli
