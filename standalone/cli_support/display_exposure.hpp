#pragma once
// `pyre render --exposure auto` (the default for PNG output): one exposure for a whole
// sequence, metered like `pyre bake --adapt auto` chooses one white (docs/colour.md).
//
//   Y_w = Σ Y² / Σ Y     over every pixel of every frame (Y < 0 counted as 0),
//   exposure_EV = log2(auto_exposure_target_Y / Y_w),
//
// Y the CIE luminance of the linear render: the emission-weighted mean luminance, the
// brightness of where the light comes from. The black background and faint fringes
// weigh nothing, a few very bright pixels do not dominate the way a maximum would. It
// scales with the scene: a sequence twice as bright gets exactly 1 EV less.
#include "pyre/render/render.hpp"

#include <array>
#include <optional>

namespace pyre {

// The metered Y_w is shown at this display-referred luminance: display white. Through
// the Tone mapped view (V' = V/√(1+V²)) that is 0.71 linear, 0.86 sRGB-encoded for a
// grey; the brighter half of the light goes into the curve's shoulder.
inline constexpr double auto_exposure_target_Y = 1.0;

// Longer side, in pixels, of the preview render that meters each frame: the exposure
// does not depend on the output size, and metering costs 1/16 of a 512² march or less.
inline constexpr int auto_exposure_preview_px = 128;

class ExposureMeter {
public:
    // Adds every pixel of `image` (3 channels, linear) with Y = weights·RGB
    // (ColourPipeline::luminance_weights of the image's colour space).
    void add(const Image& image, const std::array<double, 3>& luminance_weights);
    // Σ Y² / Σ Y; 0 when nothing was lit.
    double weighted_mean_luminance() const;
    // log2(auto_exposure_target_Y / Y_w); nullopt when nothing was lit (Σ Y = 0).
    std::optional<double> exposure_EV() const;

private:
    double sum_Y_ = 0.0, sum_Y2_ = 0.0;
};

// The preview size for `width` × `height`: the longer side auto_exposure_preview_px
// (never more than the output), the aspect kept, each side at least 1.
std::array<int, 2> exposure_preview_size(int width, int height);

}  // namespace pyre
