#pragma once
// A strip of black-body colours for looking at the colour pipeline: one column per
// temperature step from T0 to T1, two rows of swatches, the top without chromatic
// adaptation and the bottom adapted from `adapting_K` to D65 (the same as the top
// when there is none). Each column is scaled so that its largest scene-linear
// component is 1: the strip shows colour, not brightness (which spans 10 decades).
#include "cli_support/image_io.hpp"
#include "pyre/colour/colour_pipeline.hpp"

#include <optional>

namespace pyre {

struct BlackbodyStrip {
    double first_K = 800.0;
    double last_K = 3000.0;
    double step_K = 2.0;       // one pixel column per step
    int row_height_px = 48;
    int gap_px = 4;            // black line between the rows
    int tick_every_K = 500;    // short white ticks on the gap line
};

// The strip in `pipeline`'s scene_linear space, ready for write_display_png.
Image blackbody_strip(const ColourPipeline& pipeline, std::optional<double> adapting_K,
                         const BlackbodyStrip& layout = {});

}  // namespace pyre
