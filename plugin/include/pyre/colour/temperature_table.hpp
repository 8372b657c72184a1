#pragma once
// Temperature → colour tables built once, interpolated per voxel (never integrate a
// spectrum per voxel). Samples are uniform in u = 1/T, where black-body quantities
// are close to exponential (Wien: L ∝ exp(−c2 u/λ)), so linear interpolation holds
// the relative error below 1e-5 over the whole range (tests check < 1e-4 on 500–12000 K).
//
// Range and out-of-range behaviour (docs/colour.md):
//   T < cutoff_K (500 K)      zero emission (a 500 K black body is ~1e-11 of 1500 K in Y)
//   cutoff_K <= T <= max_K    interpolated
//   T > max_K (40000 K)       clamped to the max_K value
#include "pyre/colour/colour.hpp"
#include "pyre/colour/spectrum.hpp"

#include <algorithm>
#include <functional>
#include <vector>

namespace pyre {

class TemperatureTable {
public:
    static constexpr double cutoff_K = 500.0;
    static constexpr double max_K = 40000.0;
    static constexpr int default_samples = 8192;

    // Tabulates `channels` values of `f(T, out)` at `samples` points uniform in 1/T.
    TemperatureTable(int channels, const std::function<void(double temperature_K, double* out)>& f,
                     int samples = default_samples);

    // Black-body XYZ (W·m⁻²·sr⁻¹) from direct integration against the CIE 1931 2° observer.
    static const TemperatureTable& blackbody_xyz();
    // Black-body band integrals ∫_band L_λ dλ (W·m⁻²·sr⁻¹), one channel per band.
    static TemperatureTable blackbody_bands(const SpectralBands& bands);

    int channels() const { return channels_; }
    int samples() const { return samples_; }

    // Interpolated values at `temperature_K` into out[0..channels): zero below cutoff_K,
    // clamped above max_K. T must not be NaN (callers screen voxels first).
    inline void lookup(float temperature_K, float* out) const {
        if (!(temperature_K >= cutoff_f_)) {
            for (int c = 0; c < channels_; ++c) out[c] = 0.0f;
            return;
        }
        const float u = 1.0f / temperature_K;
        float s = (u - u_min_) * inv_du_;
        s = std::min(std::max(s, 0.0f), last_);
        int i = static_cast<int>(s);
        if (i >= samples_ - 1) i = samples_ - 2;
        const float w = s - static_cast<float>(i);
        const float* a = values_.data() + static_cast<size_t>(i) * static_cast<size_t>(channels_);
        const float* b = a + channels_;
        for (int c = 0; c < channels_; ++c) out[c] = a[c] + w * (b[c] - a[c]);
    }

    // lookup() for a three-channel table (channels() == 3), without branches: the
    // per-voxel path.
    inline void lookup_xyz(float temperature_K, float* out) const {
        const float keep = temperature_K >= cutoff_f_ ? 1.0f : 0.0f;  // NaN: 0
        const float T = temperature_K >= cutoff_f_ ? temperature_K : cutoff_f_;
        float s = (1.0f / T - u_min_) * inv_du_;
        s = std::min(std::max(s, 0.0f), last_);
        const int i = std::min(static_cast<int>(s), samples_ - 2);
        const float w = s - static_cast<float>(i);
        const float* a = values_.data() + static_cast<size_t>(i) * 3;
        out[0] = keep * (a[0] + w * (a[3] - a[0]));
        out[1] = keep * (a[1] + w * (a[4] - a[1]));
        out[2] = keep * (a[2] + w * (a[5] - a[2]));
    }

    // The first three channels as XYZ, interpolated in double precision.
    XYZ xyz(double temperature_K) const;

private:
    int channels_;
    int samples_;
    float u_min_, inv_du_, last_, cutoff_f_;
    std::vector<float> values_;  // samples_ × channels_, interleaved
};

}  // namespace pyre
