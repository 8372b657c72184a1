#include "medium/lattice_fill.hpp"

#include "colour/kirchhoff.hpp"

namespace pyre::detail {

void emission_from_temperature(const TemperatureTable& table, const float* T_K, long n, float scale, int bands,
                               float* data, std::size_t nc) {
#pragma omp parallel for schedule(static)
    for (long v = 0; v < n; ++v) {
        float* out = data + v * nc;
        const float t = T_K[static_cast<std::size_t>(v)];
        if (!(t > 0.0f) || out[0] == 0.0f) {
            for (int b = 0; b < bands; ++b) out[1 + b] = 0.0f;
            continue;
        }
        kirchhoff_emission(table, t, out[0] * scale, out + 1);
    }
}

void unfold_core_spectrum(const float* core_rgb, long n, const double (&rgb_per_radiance)[3], double scale,
                          const std::vector<double>& band_fractions, float* data, std::size_t nc) {
    const double* c = rgb_per_radiance;
    const double cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    if (!(cc > 0.0)) return;
    const int bands = static_cast<int>(band_fractions.size());
    std::vector<float> k(band_fractions.size());
    for (int b = 0; b < bands; ++b)
        k[static_cast<std::size_t>(b)] = static_cast<float>(scale * band_fractions[static_cast<std::size_t>(b)] / cc);
    const float c0 = float(c[0]), c1 = float(c[1]), c2 = float(c[2]);
#pragma omp parallel for schedule(static)
    for (long v = 0; v < n; ++v) {
        const float* q = core_rgb + v * 3;
        const float w_cc = q[0] * c0 + q[1] * c1 + q[2] * c2;  // w × |c|²
        if (w_cc == 0.0f) continue;
        float* out = data + v * nc;
        for (int b = 0; b < bands; ++b) out[1 + b] += w_cc * k[static_cast<std::size_t>(b)];
    }
}

}  // namespace pyre::detail
