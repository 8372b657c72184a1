// The lattice's emission stages, one at a time: emission from temperature is σa times
// Planck's band radiance (Kirchhoff), zero where T or σa is zero; the chemiluminescence
// unfolded from emission_core adds w × scale × the spectrum's share to each band, w
// recovered exactly from w × c.
#include "medium/lattice_fill.hpp"
#include "pyre/colour/spectrum.hpp"

#include <catch2/catch.hpp>

#include <vector>

using namespace pyre;

TEST_CASE("emission from temperature is sigma_a times the band's Planck radiance, zero without heat or sigma_a",
          "[unit][medium]") {
    SpectralBands bands;
    bands.count = 4;
    const TemperatureTable table = TemperatureTable::blackbody_bands(bands);
    const std::size_t nc = 1 + bands.count;
    // σa, then junk that the stage must overwrite.
    std::vector<float> data = {2.0f, 9, 9, 9, 9, 0.5f, 9, 9, 9, 9, 0.0f, 9, 9, 9, 9, 3.0f, 9, 9, 9, 9};
    const std::vector<float> T_K = {1500.0f, 2200.0f, 1800.0f, 0.0f};
    const float scale = 0.25f;
    detail::emission_from_temperature(table, T_K.data(), 4, scale, bands.count, data.data(), nc);
    for (int v = 0; v < 2; ++v)
        for (int b = 0; b < bands.count; ++b) {
            const double sigma_a = v == 0 ? 2.0 : 0.5;
            const double expected =
                sigma_a * double(scale) *
                planck_band_radiance(bands.lower_nm(b), bands.upper_nm(b), double(T_K[std::size_t(v)]));
            INFO("voxel " << v << ", band " << b);
            CHECK(data[v * nc + 1 + b] == Approx(expected).epsilon(2e-3));  // the table's interpolation
        }
    for (int b = 0; b < bands.count; ++b) {
        CHECK(data[2 * nc + 1 + b] == 0.0f);  // σa = 0: no emission, whatever T
        CHECK(data[3 * nc + 1 + b] == 0.0f);  // T = 0
    }
    CHECK(data[0] == 2.0f);  // σa untouched
}

TEST_CASE("the chemiluminescence unfolds onto the bands as w x scale x the spectrum's share", "[unit][medium]") {
    const double c[3] = {0.2, 0.5, 1.5};  // RGB of unit sheet radiance
    const std::vector<double> fractions = {0.1, 0.6, 0.3};
    const std::size_t nc = 1 + fractions.size();
    const float w[3] = {4.0f, 0.0f, 0.5f};  // sheet radiance per metre in three voxels
    std::vector<float> core_rgb;
    for (float wv : w)
        for (double ck : c) core_rgb.push_back(static_cast<float>(double(wv) * ck));
    std::vector<float> data(3 * nc, 1.0f);  // thermal emission already there: added to
    const double scale = 2.0;
    detail::unfold_core_spectrum(core_rgb.data(), 3, c, scale, fractions, data.data(), nc);
    for (int v = 0; v < 3; ++v)
        for (std::size_t b = 0; b < fractions.size(); ++b) {
            INFO("voxel " << v << ", band " << b);
            CHECK(data[v * nc + 1 + b] == Approx(1.0 + double(w[v]) * scale * fractions[b]).epsilon(1e-6));
        }
    CHECK(data[nc + 1] == 1.0f);  // w = 0: nothing added
    // No colour, nothing to project on: the bands are left as they are.
    const double black[3] = {0.0, 0.0, 0.0};
    std::vector<float> untouched(3 * nc, 1.0f);
    detail::unfold_core_spectrum(core_rgb.data(), 3, black, scale, fractions, untouched.data(), nc);
    for (float x : untouched) CHECK(x == 1.0f);
}
