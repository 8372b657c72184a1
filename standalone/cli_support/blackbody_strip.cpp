#include "cli_support/blackbody_strip.hpp"

#include "pyre/colour/spectrum.hpp"

#include <algorithm>
#include <cmath>

namespace pyre {

Image blackbody_strip(const ColourPipeline& pipeline, std::optional<double> adapting_K,
                         const BlackbodyStrip& layout) {
    const std::string space = pipeline.scene_linear_space();
    const RGBFromXYZ plain = pipeline.rgb_from_xyz(space, std::nullopt);
    const RGBFromXYZ adapted =
        adapting_K ? pipeline.rgb_from_xyz(space, blackbody_xyz(*adapting_K)) : plain;
    const int columns = static_cast<int>(std::lround((layout.last_K - layout.first_K) / layout.step_K)) + 1;
    const int height = 2 * layout.row_height_px + layout.gap_px;
    Image image(columns, height, 3, space);
    for (int x = 0; x < columns; ++x) {
        const double T = layout.first_K + x * layout.step_K;
        const XYZ c = blackbody_xyz(T);
        for (int row = 0; row < 2; ++row) {
            const RGB rgb = (row == 0 ? plain : adapted)(c);
            const double peak = std::max({rgb.r, rgb.g, rgb.b});
            const double s = peak > 0.0 ? 1.0 / peak : 0.0;
            const int y0 = row * (layout.row_height_px + layout.gap_px);
            for (int y = y0; y < y0 + layout.row_height_px; ++y) {
                float* p = image.at(x, y);
                p[0] = static_cast<float>(rgb.r * s);
                p[1] = static_cast<float>(rgb.g * s);
                p[2] = static_cast<float>(rgb.b * s);
            }
        }
        const bool tick = layout.tick_every_K > 0 &&
                          std::fmod(T + 0.5 * layout.step_K, layout.tick_every_K) < layout.step_K;
        if (tick)
            for (int y = layout.row_height_px; y < layout.row_height_px + layout.gap_px; ++y)
                std::fill(image.at(x, y), image.at(x, y) + 3, 1.0f);
    }
    return image;
}

}  // namespace pyre
