// `pyre export povray IN.vdb -o DIR`: the volume as a POV-Ray 3.7 media scene.
#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "validation/povray/dense_volume.hpp"
#include "validation/povray/pov_scene.hpp"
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
struct ExportPovrayOptions {
    std::string input;
    std::string output_dir;
    povray::ViewOptions view;
    povray::PovSettings pov;
    std::optional<double> sigma_a_per_density;
};

void create_directory(const std::string& dir) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir, ec))
        throw Error(ErrorKind::OutputFile, dir + ": cannot create the output directory");
}
}  // namespace

CommandRun add_export_command(CLI::App& app, const GlobalOptions& global) {
    auto* exp = app.add_subcommand("export", "Export a volume for another renderer");
    exp->require_subcommand(1, 1);
    auto opts = std::make_shared<ExportPovrayOptions>();
    auto* pov = exp->add_subcommand(
        "povray", "POV-Ray 3.7 media scene: 16-bit df3 fields (emission R, G, B, absorption), a .pov "
                  "reproducing `pyre render`'s camera, and run.sh");
    pov->add_option("input", opts->input, "Input VDB with `emission` (vec3s) and optional `density`")
        ->required();
    pov->add_option("-o,--output", opts->output_dir, "Output directory (created if missing)")->required();
    opts->view.add_to(pov);
    pov->add_option("--sigma-a-per-density", opts->sigma_a_per_density,
                    "Absorption per unit density, 1/m (default: the file's pyre:sigma_a_per_density, else 1)");
    pov->add_option("--pov-intervals", opts->pov.intervals, "POV-Ray media intervals (default 256, at most 256)")
        ->check(CLI::Range(1, 256));
    pov->add_option("--pov-samples", opts->pov.samples,
                    "POV-Ray samples per interval (default: keep its step <= 0.3 voxel)")
        ->check(cli::NonNegativeNumber);

    return [opts, &global]() -> int {
        MediumOptions medium_options;
        medium_options.sigma_a_per_density_per_m = opts->sigma_a_per_density;
        const GridMedium medium = load_medium(opts->input, medium_options);
        const Camera camera = opts->view.camera_for(medium.bounds());
        std::error_code ec;
        const bool existed = fs::exists(opts->output_dir, ec);
        create_directory(opts->output_dir);
        povray::PovScene scene;
        try {
            scene = povray::write_povray_scene(povray::dense_volume_from(medium), camera, opts->output_dir,
                                               opts->pov, opts->input);
        } catch (...) {
            // A directory this run made and left empty goes with the failure.
            if (!existed && fs::is_empty(opts->output_dir, ec)) fs::remove(opts->output_dir, ec);
            throw;
        }
        if (!global.quiet) {
            const auto& l = medium.lattice();
            std::printf("pyre export povray: %s (%d x %d x %d voxels) -> %s/\n", opts->input.c_str(), l.nx,
                        l.ny, l.nz, opts->output_dir.c_str());
            std::printf("  %s, %s, df3 fields; POV-Ray step <= %.3g voxel\n", scene.scene_file.c_str(),
                        scene.script_file.c_str(), scene.max_step_voxels);
            std::printf("  render: (cd %s && %s)\n", opts->output_dir.c_str(), scene.command_line().c_str());
        }
        return 0;
    };
}

}  // namespace pyre::cli
