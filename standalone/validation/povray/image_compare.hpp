#pragma once
// Comparing a render with a reference image: relative error over lit pixels, PSNR,
// a false-colour error map; reading and writing the linear images involved.
#include "pyre/render/render.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pyre::povray {

// A pixel's brightness for these metrics is the sum of its three channels, B = R + G + B.
struct ErrorMetrics {
    double mean_relative = 0.0;  // mean of |Σ(test − ref)| / Σref over lit pixels
    double max_relative = 0.0;   // its maximum
    double psnr_db = 0.0;        // 10·log10(peak² / MSE) over all pixels and channels
    double peak = 0.0;           // largest reference channel value
    std::size_t lit_pixels = 0;  // pixels with B_ref > lit_fraction · max B_ref
};

// Per pixel the error is Σ_c |test_c − ref_c| / Σ_c ref_c. Throws pyre::Error
// (InvalidArgument) when the images differ in size or are not 3-channel.
ErrorMetrics compare_images(const Image& test, const Image& reference, double lit_fraction = 0.01);

// 8-bit sRGB-encoded RGB pixels, rows top to bottom.
struct Rgb8Image {
    int width = 0, height = 0;
    std::vector<std::uint8_t> pixels;  // 3 per pixel
};

// Signed error Σ(test − ref)/Σref per lit pixel: blue (−full_scale) → white (0) → red
// (+full_scale), clipped; pixels that are not lit are black.
Rgb8Image false_colour_error(const Image& test, const Image& reference, double full_scale,
                             double lit_fraction = 0.01);

// Reads the first three channels of an image file (EXR from POV-Ray) as linear floats.
// Throws pyre::Error(InputFile) naming the file when it cannot be read.
Image read_linear_rgb(const std::string& path);
// Writes a 3-channel linear image as a float EXR, atomically.
void write_linear_exr(const std::string& path, const Image& image);
// Writes an 8-bit RGB PNG, atomically.
void write_png(const std::string& path, const Rgb8Image& image);

}  // namespace pyre::povray
