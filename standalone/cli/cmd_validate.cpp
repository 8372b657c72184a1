// `pyre validate povray IN.vdb`: the marcher against POV-Ray on the same volume and
// camera; `pyre validate scene NAME -o OUT.vdb`: the procedural validation volumes.
#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli/enum_option.hpp"
#include "validation/povray/synthetic_volume.hpp"
#include "validation/povray/validation.hpp"
#include "cli/view_options.hpp"
#include "pyre/core/error.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/medium/grid_medium.hpp"

#include <cstdio>
#include <filesystem>
#include <optional>

namespace fs = std::filesystem;

namespace pyre::cli {

namespace {

struct ValidatePovrayOptions {
    std::string input;
    std::string output_dir = "validate-povray";
    povray::ViewOptions view;
    povray::ValidationOptions validation;
    std::optional<double> sigma_a_per_density;
};

struct SceneOptions {
    std::string output;
    povray::SyntheticSpec spec;
};

int run_validate_povray(const ValidatePovrayOptions& o, const GlobalOptions& global) {
    MediumOptions medium_options;
    medium_options.sigma_a_per_density_per_m = o.sigma_a_per_density;
    const GridMedium medium = load_medium(o.input, medium_options);
    const Camera camera = o.view.camera_for(medium.bounds());
    std::error_code ec;
    fs::create_directories(o.output_dir, ec);
    if (!fs::is_directory(o.output_dir, ec))
        throw Error(ErrorKind::OutputFile, o.output_dir + ": cannot create the output directory");

    povray::ValidationOptions v = o.validation;
    v.output_dir = o.output_dir;
    v.source = o.input;
    const povray::ValidationReport r = povray::validate_against_povray(medium, camera, v);

    if (!global.quiet) {
        const auto& l = medium.lattice();
        std::printf("pyre validate povray: %s, %d x %d x %d voxels, %d x %d pixels\n", o.input.c_str(), l.nx,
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
    return r.passed ? 0 : 7;
}

int run_make_scene(const SceneOptions& o, const GlobalOptions& global) {
    const povray::SyntheticSpec& spec = o.spec;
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
    pov->add_option("input", po->input, "Input VDB with `emission` (vec3s) and optional `density`")->required();
    pov->add_option("-o,--output", po->output_dir,
                    "Output directory for both images, error.png, error_vs_step.png and the POV-Ray scene "
                    "(default validate-povray)");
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
                    "POV-Ray samples per interval (default: keep its step <= 0.3 voxel)")
        ->check(cli::NonNegativeNumber);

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
        if (pov->parsed()) return run_validate_povray(*po, global);
        return run_make_scene(*so, global);
    };
}

}  // namespace pyre::cli
