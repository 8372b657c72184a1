#include "cli_support/display_exposure.hpp"

#include <algorithm>
#include <cmath>

namespace pyre {

void ExposureMeter::add(const Image& image, const std::array<double, 3>& w) {
    double sum_Y = 0.0, sum_Y2 = 0.0;
    const std::size_t n = image.pixels.size() / 3;
    for (std::size_t k = 0; k < n; ++k) {
        const float* p = image.pixels.data() + 3 * k;
        const double Y = w[0] * double(p[0]) + w[1] * double(p[1]) + w[2] * double(p[2]);
        if (Y > 0.0) {  // also drops NaN
            sum_Y += Y;
            sum_Y2 += Y * Y;
        }
    }
    sum_Y_ += sum_Y;
    sum_Y2_ += sum_Y2;
}

double ExposureMeter::weighted_mean_luminance() const { return sum_Y_ > 0.0 ? sum_Y2_ / sum_Y_ : 0.0; }

std::optional<double> ExposureMeter::exposure_EV() const {
    const double Y_w = weighted_mean_luminance();
    if (!(Y_w > 0.0) || !std::isfinite(Y_w)) return std::nullopt;
    return std::log2(auto_exposure_target_Y / Y_w);
}

std::array<int, 2> exposure_preview_size(int width, int height) {
    const int longer = std::max(width, height);
    if (longer <= auto_exposure_preview_px) return {width, height};
    const double s = double(auto_exposure_preview_px) / longer;
    return {std::max(1, int(std::lround(width * s))), std::max(1, int(std::lround(height * s)))};
}

}  // namespace pyre
