#include "cli_support/image_io.hpp"
#include "validation/povray/image_compare.hpp"

#include "pyre/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pyre::povray {

namespace {

void require_comparable(const Image& a, const Image& b) {
    if (a.width != b.width || a.height != b.height || a.channels != 3 || b.channels != 3)
        throw Error(ErrorKind::InvalidArgument,
                    "image comparison: sizes differ (" + std::to_string(a.width) + "x" +
                        std::to_string(a.height) + " vs " + std::to_string(b.width) + "x" +
                        std::to_string(b.height) + ") or an image is not RGB");
}

double brightness(const float* p) { return double(p[0]) + double(p[1]) + double(p[2]); }

double max_brightness(const Image& image) {
    double m = 0.0;
    for (std::size_t i = 0; i + 2 < image.pixels.size(); i += 3)
        m = std::max(m, brightness(&image.pixels[i]));
    return m;
}

}  // namespace

ErrorMetrics compare_images(const Image& test, const Image& reference, double lit_fraction) {
    require_comparable(test, reference);
    ErrorMetrics m;
    const double threshold = lit_fraction * max_brightness(reference);
    double sum_relative = 0.0, sum_squared = 0.0;
    const std::size_t n = std::size_t(reference.width) * reference.height;
    for (std::size_t i = 0; i < n; ++i) {
        const float* t = &test.pixels[3 * i];
        const float* r = &reference.pixels[3 * i];
        double abs_diff = 0.0;
        for (int c = 0; c < 3; ++c) {
            const double d = double(t[c]) - double(r[c]);
            abs_diff += std::abs(d);
            sum_squared += d * d;
            m.peak = std::max(m.peak, double(r[c]));
        }
        const double b = brightness(r);
        if (b > threshold && b > 0.0) {
            const double rel = abs_diff / b;
            sum_relative += rel;
            m.max_relative = std::max(m.max_relative, rel);
            ++m.lit_pixels;
        }
    }
    m.mean_relative = m.lit_pixels ? sum_relative / double(m.lit_pixels) : 0.0;
    const double mse = sum_squared / (3.0 * double(n));
    m.psnr_db = mse > 0.0 ? 10.0 * std::log10(m.peak * m.peak / mse)
                          : std::numeric_limits<double>::infinity();
    return m;
}

Rgb8Image false_colour_error(const Image& test, const Image& reference, double full_scale,
                             double lit_fraction) {
    require_comparable(test, reference);
    Rgb8Image out;
    out.width = reference.width;
    out.height = reference.height;
    out.pixels.assign(std::size_t(out.width) * out.height * 3, 0);
    const double threshold = lit_fraction * max_brightness(reference);
    for (std::size_t i = 0; i < std::size_t(out.width) * out.height; ++i) {
        const float* t = &test.pixels[3 * i];
        const float* r = &reference.pixels[3 * i];
        const double b = brightness(r);
        if (!(b > threshold && b > 0.0)) continue;
        const double e = std::clamp((brightness(t) - b) / (b * full_scale), -1.0, 1.0);
        // Diverging map: white at zero, towards red (test brighter) or blue (darker).
        const double fade = 1.0 - std::abs(e);
        const double red = e > 0 ? 1.0 : fade, blue = e < 0 ? 1.0 : fade;
        out.pixels[3 * i + 0] = std::uint8_t(std::lround(255.0 * red));
        out.pixels[3 * i + 1] = std::uint8_t(std::lround(255.0 * fade));
        out.pixels[3 * i + 2] = std::uint8_t(std::lround(255.0 * blue));
    }
    return out;
}

// Linear float images go through the project's image I/O (standalone/image_io.hpp).
Image read_linear_rgb(const std::string& path) {
    return read_rgb_image(path);
}

void write_linear_exr(const std::string& path, const Image& image) {
    if (image.channels != 3)
        throw Error(ErrorKind::InvalidArgument, path + ": only RGB images are written here");
    write_exr(path, image);
}

void write_png(const std::string& path, const Rgb8Image& image) {
    write_png_rgb8(path, image.width, image.height, image.pixels);
}

}  // namespace pyre::povray
