#pragma once
// `pyre validate povray`: the same medium and camera through POV-Ray (an independent
// renderer) and through pyre's marcher, compared over lit pixels.
#include "validation/povray/error_plot.hpp"
#include "validation/povray/image_compare.hpp"
#include "validation/povray/pov_scene.hpp"

#include <string>
#include <vector>

namespace pyre {
class GridMedium;
}

namespace pyre::povray {

struct ValidationOptions {
    double tolerance_percent = 0.5;  // on the mean relative error at `step_voxels`
    double step_voxels = 0.5;        // pyre's Δx judged against the tolerance (pyre render's default)
    std::vector<double> sweep_voxels = {2.0, 1.0, 0.5, 0.25};  // steps for the error plot
    PovSettings pov;
    std::string output_dir;  // must exist; POV-Ray's scene goes to <output_dir>/povray/
    std::string source;      // the input's name, for the scene's comment
};

struct StepResult {
    double step_voxels = 0.0;
    ErrorMetrics metrics;  // pyre at this step against POV-Ray
    double render_s = 0.0;
};

struct ValidationReport {
    PovScene scene;
    double export_s = 0.0;     // writing df3 files and the scene
    double povray_s = 0.0;     // POV-Ray's process, start to exit
    StepResult judged;         // at options.step_voxels
    std::vector<StepResult> sweep;
    bool passed = false;       // judged.metrics.mean_relative <= tolerance
    // Files written into output_dir.
    std::string pyre_image, povray_image, error_image, plot_image;
};

// Exports the medium, runs POV-Ray, renders the same camera with pyre's marcher at
// each step (no jitter, no walls, no early termination), writes pyre.exr, povray.exr
// (linear, the emission's colour space), error.png (false colour, ±2× tolerance) and
// error_vs_step.png. Throws pyre::Error as write_povray_scene and run_povray do.
ValidationReport validate_against_povray(const GridMedium& medium, const Camera& camera,
                                         const ValidationOptions& options);

// pyre's image of `medium` for the comparison: step Δx = step_voxels voxels, exact
// quadrature, no jitter, walls or early termination. `seconds` receives the render time.
Image render_for_comparison(const GridMedium& medium, const Camera& camera, double step_voxels,
                            double* seconds = nullptr);

}  // namespace pyre::povray
