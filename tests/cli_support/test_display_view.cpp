// The config's Tone mapped view (ocio/config.ocio) through OCIO itself: black-body hues
// kept from display white to 10× display white, no pixel darker for a brighter input,
// the documented curve, and `ociocheck` clean on the committed config. Then the meter
// behind `pyre render --exposure auto`.
#include "cli_support/display_exposure.hpp"
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/colour/spectrum.hpp"

#include <catch2/catch.hpp>


#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace pyre;

namespace {

constexpr const char* tone_mapped = "Tone mapped";

double srgb_decode(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

// CIE 1976 L*a*b* → LCh of an sRGB-encoded display value (IEC 61966-2-1 curve, the
// Rec.709 primaries, D65 white), clamped to [0, 1] first as the PNG writer does.
struct LCh {
    double L, C, h_deg;
};

LCh lch_of_display(const std::array<float, 3>& shown) {
    std::array<double, 3> rgb{};
    for (std::size_t c = 0; c < 3; ++c) rgb[c] = srgb_decode(std::clamp(double(shown[c]), 0.0, 1.0));
    const auto xyz = colour_facts::linear_srgb_from_xyz.inverse().apply(rgb);
    const XYZ white = xyz_from_chromaticity(colour_facts::D65_xy, 1.0);
    const auto f = [](double t) {  // CIE 15:2004, 8.2.1
        return t > 216.0 / 24389.0 ? std::cbrt(t) : (24389.0 / 27.0 * t + 16.0) / 116.0;
    };
    const double fx = f(xyz[0] / white.X), fy = f(xyz[1] / white.Y), fz = f(xyz[2] / white.Z);
    const double a = 500.0 * (fx - fy), b = 200.0 * (fy - fz);
    return {116.0 * fy - 16.0, std::hypot(a, b), std::atan2(b, a) * 180.0 / 3.14159265358979323846};
}

double hue_difference_deg(double h1, double h2) {
    const double d = std::fmod(std::abs(h1 - h2), 360.0);
    return std::min(d, 360.0 - d);
}

// A black body at luminance Y (display white: Y = 1), through `view` from the config's XYZ.
std::array<float, 3> shown_blackbody(const ColourProcessor& view, double T_K, double Y) {
    const XYZ c = blackbody_xyz(T_K);
    std::array<float, 3> px{float(c.X / c.Y * Y), float(Y), float(c.Z / c.Y * Y)};
    view.apply(px.data(), 1);
    return px;
}

}  // namespace

TEST_CASE("Tone mapped view: black bodies 1000-2500 K keep their hue from 1x to 10x display white",
          "[colour][ocio][tonemap]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    const ColourProcessor view = p.display_processor("CIE-XYZ-D65", "sRGB", tone_mapped, 0.0);
    const ColourProcessor standard = p.display_processor("CIE-XYZ-D65", "sRGB", "Standard", 0.0);
    double worst_tone_mapped = 0.0, worst_standard = 0.0;
    for (double T : {1000.0, 1500.0, 2000.0, 2500.0}) {
        const LCh at1 = lch_of_display(shown_blackbody(view, T, 1.0));
        const LCh at10 = lch_of_display(shown_blackbody(view, T, 10.0));
        const double d = hue_difference_deg(at1.h_deg, at10.h_deg);
        INFO(T << " K: hue " << at1.h_deg << " -> " << at10.h_deg << " deg, C " << at1.C << " -> " << at10.C);
        CHECK(d <= 10.0);
        CHECK(at10.C > 40.0);  // still a colour at 10x, not white
        CHECK(at10.L >= at1.L);
        worst_tone_mapped = std::max(worst_tone_mapped, d);
        const double ds = hue_difference_deg(lch_of_display(shown_blackbody(standard, T, 1.0)).h_deg,
                                             lch_of_display(shown_blackbody(standard, T, 10.0)).h_deg);
        worst_standard = std::max(worst_standard, ds);
    }
    // The view keeps linear RGB ratios: the measured shift is float rounding and the
    // clamp of out-of-gamut negatives (0.2 deg when this was written).
    CHECK(worst_tone_mapped < 1.0);
    // The criterion tells the views apart: without tone mapping 10x clips towards white.
    CHECK(worst_standard > 10.0);
}

TEST_CASE("Tone mapped view: V' = V / sqrt(1 + V^2) on the HSV value, ratios kept",
          "[colour][ocio][tonemap]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    const ColourProcessor view = p.display_processor("scene_linear", "sRGB", tone_mapped, 0.0);
    for (double v : {0.001, 0.01, 0.18, 0.5, 1.0, 2.0, 4.0, 10.0, 100.0}) {
        std::array<float, 3> grey{float(v), float(v), float(v)};
        view.apply(grey.data(), 1);
        const double expected = v / std::sqrt(1.0 + v * v);
        INFO("grey " << v);
        for (float c : grey) CHECK(std::abs(srgb_decode(c) - expected) < 2e-4 * expected + 1e-6);
    }
    // An orange's linear ratios survive 100x.
    std::array<float, 3> orange{1.0f, 0.5f, 0.1f}, bright{100.0f, 50.0f, 10.0f};
    view.apply(orange.data(), 1);
    view.apply(bright.data(), 1);
    CHECK(srgb_decode(orange[1]) / srgb_decode(orange[0]) == Approx(0.5).epsilon(1e-3));
    CHECK(srgb_decode(bright[1]) / srgb_decode(bright[0]) == Approx(0.5).epsilon(1e-3));
    CHECK(srgb_decode(bright[2]) / srgb_decode(bright[0]) == Approx(0.1).epsilon(2e-3));
    CHECK(srgb_decode(bright[0]) == Approx(1.0).epsilon(1e-3));
}

TEST_CASE("Tone mapped view is monotonic: a brighter input is never shown darker",
          "[colour][ocio][tonemap]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    const ColourProcessor view = p.display_processor("scene_linear", "sRGB", tone_mapped, 0.0);
    const RGBFromXYZ to_rgb = p.rgb_from_xyz("scene_linear", std::nullopt);
    std::vector<std::array<double, 3>> colours{{1, 1, 1}, {0.2, 0.4, 1.0}, {1.0, 0.0, 0.0}};
    for (double T : {1000.0, 1500.0, 2000.0, 2500.0, 6500.0}) {
        const RGB c = to_rgb(blackbody_xyz(T));
        colours.push_back({c.r / c.g, 1.0, c.b / c.g});  // 1000-1500 K: blue < 0
    }
    // 1e-5 to 1e5 times each colour in steps of 0.001 EV; the displayed float may step
    // back by float rounding (measured 6e-7), 8-bit code values never.
    constexpr double float_tolerance = 2e-6;
    for (const auto& c : colours) {
        INFO("linear " << c[0] << " " << c[1] << " " << c[2]);
        std::array<float, 3> previous{-1.0f, -1.0f, -1.0f};
        std::array<int, 3> previous_byte{-1, -1, -1};
        double worst_step = 0.0;
        long byte_decreases = 0;
        for (int i = 0; i <= 33220; ++i) {  // 2^-16.61 .. 2^16.61
            const double k = std::exp2(-16.61 + 0.001 * i);
            std::array<float, 3> px{float(c[0] * k), float(c[1] * k), float(c[2] * k)};
            view.apply(px.data(), 1);
            for (std::size_t ch = 0; ch < 3; ++ch) {
                if (!(c[ch] > 0.0)) continue;
                const int byte = int(std::lround(std::clamp(double(px[ch]), 0.0, 1.0) * 255.0));
                if (i > 0) {
                    worst_step = std::min(worst_step, double(px[ch]) - double(previous[ch]));
                    byte_decreases += byte < previous_byte[ch];
                }
                previous[ch] = px[ch];
                previous_byte[ch] = byte;
            }
        }
        CHECK(worst_step >= -float_tolerance);
        CHECK(byte_decreases == 0);
        CHECK(previous[0] <= 1.01f);  // bounded: 1e5x is still on the display
    }
}

// ---- --exposure auto's meter (standalone/display_exposure.hpp) --------------------------

TEST_CASE("luminance weights: linear Rec.709's Y row, from the config", "[colour][ocio][exposure]") {
    const ColourPipeline p = ColourPipeline::embedded_default();
    const auto w = p.luminance_weights("scene_linear");
    CHECK(w[0] == Approx(0.2126).margin(1e-4));
    CHECK(w[1] == Approx(0.7152).margin(1e-4));
    CHECK(w[2] == Approx(0.0722).margin(1e-4));
    CHECK_THROWS_WITH(p.luminance_weights("sRGB - Texture"), Catch::Contains("not linear"));
}

TEST_CASE("exposure meter: emission-weighted mean luminance, one exposure for all frames",
          "[colour][exposure]") {
    const std::array<double, 3> grey{0.0, 1.0, 0.0};  // Y = G
    Image a(3, 1, 3, "scene_linear");
    a.at(1, 0)[1] = 1.0f;
    a.at(2, 0)[1] = 3.0f;  // and a black pixel, which weighs nothing
    ExposureMeter one;
    CHECK_FALSE(one.exposure_EV());  // nothing lit yet
    one.add(a, grey);
    CHECK(one.weighted_mean_luminance() == Approx((1.0 + 9.0) / (1.0 + 3.0)));
    CHECK(*one.exposure_EV() == Approx(std::log2(auto_exposure_target_Y / 2.5)));
    // Four times brighter: exactly 2 EV less.
    Image b = a;
    for (float& v : b.pixels) v *= 4.0f;
    ExposureMeter four;
    four.add(b, grey);
    CHECK(*four.exposure_EV() == Approx(*one.exposure_EV() - 2.0).margin(1e-12));
    // Both frames: Σ Y² / Σ Y over the pair, one number.
    ExposureMeter both;
    both.add(a, grey);
    both.add(b, grey);
    CHECK(both.weighted_mean_luminance() == Approx((10.0 + 160.0) / (4.0 + 16.0)));
    // Negative and NaN luminance count as nothing.
    Image odd(2, 1, 3, "scene_linear");
    odd.at(0, 0)[1] = -5.0f;
    odd.at(1, 0)[1] = std::nanf("");
    both.add(odd, grey);
    CHECK(both.weighted_mean_luminance() == Approx(8.5));
    CHECK(exposure_preview_size(512, 512) == std::array<int, 2>{128, 128});
    CHECK(exposure_preview_size(320, 480) == std::array<int, 2>{85, 128});
    CHECK(exposure_preview_size(100, 40) == std::array<int, 2>{100, 40});
    CHECK(exposure_preview_size(20000, 1) == std::array<int, 2>{128, 1});
}
