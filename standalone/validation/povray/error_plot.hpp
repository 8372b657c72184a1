#pragma once
// A small log–log plot of error against the marcher's step, drawn with OpenImageIO's
// ImageBufAlgo (lines, boxes, text in DejaVu Sans) into an 8-bit RGB image.
#include "validation/povray/image_compare.hpp"

#include <string>
#include <vector>

namespace pyre::povray {

struct StepError {
    double step_voxels = 0.0;    // the marcher's Δx in voxels
    double mean_relative = 0.0;  // mean relative error (fraction, not %)
    double max_relative = 0.0;
};

// Mean (orange squares) and max (blue diamonds) relative error in % on a log axis against
// the step in voxels on a log2 axis (largest step on the left), with the tolerance as
// a dashed line. Points with zero error are drawn on the bottom edge. Throws
// pyre::Error(External) when the font cannot be read. Throws
// pyre::Error(External) when OpenImageIO cannot draw (no font).
Rgb8Image plot_error_vs_step(const std::vector<StepError>& points, double tolerance_relative,
                             const std::string& title);

}  // namespace pyre::povray
