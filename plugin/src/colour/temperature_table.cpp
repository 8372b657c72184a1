#include "pyre/colour/temperature_table.hpp"

#include "pyre/core/error.hpp"

#include <omp.h>

namespace pyre {

TemperatureTable::TemperatureTable(int channels,
                                   const std::function<void(double, double*)>& f, int samples)
    : channels_(channels), samples_(samples) {
    if (channels < 1 || samples < 2)
        throw Error(ErrorKind::InvalidArgument, "temperature table needs >= 1 channel, >= 2 samples");
    const double u_min = 1.0 / max_K, u_max = 1.0 / cutoff_K;
    const double du = (u_max - u_min) / (samples - 1);
    u_min_ = static_cast<float>(u_min);
    inv_du_ = static_cast<float>(1.0 / du);
    last_ = static_cast<float>(samples - 1);
    cutoff_f_ = static_cast<float>(cutoff_K);
    values_.resize(static_cast<size_t>(samples) * static_cast<size_t>(channels));
#pragma omp parallel for schedule(dynamic, 64)
    for (int i = 0; i < samples; ++i) {
        // The last sample sits exactly at cutoff_K, the first at max_K.
        const double u = (i == samples - 1) ? u_max : u_min + i * du;
        std::vector<double> out(static_cast<size_t>(channels));
        f(1.0 / u, out.data());
        for (int c = 0; c < channels; ++c)
            values_[static_cast<size_t>(i) * static_cast<size_t>(channels) + static_cast<size_t>(c)] =
                static_cast<float>(out[static_cast<size_t>(c)]);
    }
}

const TemperatureTable& TemperatureTable::blackbody_xyz() {
    static const TemperatureTable table(3, [](double T, double* out) {
        const XYZ c = pyre::blackbody_xyz(T);
        out[0] = c.X;
        out[1] = c.Y;
        out[2] = c.Z;
    });
    return table;
}

TemperatureTable TemperatureTable::blackbody_bands(const SpectralBands& bands) {
    if (bands.count < 1)
        throw Error(ErrorKind::InvalidArgument, "spectral bands: count must be >= 1");
    return TemperatureTable(bands.count, [&bands](double T, double* out) {
        for (int b = 0; b < bands.count; ++b)
            out[b] = planck_band_radiance(bands.lower_nm(b), bands.upper_nm(b), T);
    });
}

XYZ TemperatureTable::xyz(double temperature_K) const {
    if (channels_ < 3) throw Error(ErrorKind::InvalidArgument, "temperature table has < 3 channels");
    if (!(temperature_K >= cutoff_K)) return {};
    const double u_min = 1.0 / max_K, u_max = 1.0 / cutoff_K;
    double s = (1.0 / temperature_K - u_min) / (u_max - u_min) * (samples_ - 1);
    s = std::min(std::max(s, 0.0), static_cast<double>(samples_ - 1));
    int i = static_cast<int>(s);
    if (i >= samples_ - 1) i = samples_ - 2;
    const double w = s - i;
    const float* a = values_.data() + static_cast<size_t>(i) * static_cast<size_t>(channels_);
    const float* b = a + channels_;
    const auto lerp = [w](float p, float q) { return double(p) + w * (double(q) - double(p)); };
    return {lerp(a[0], b[0]), lerp(a[1], b[1]), lerp(a[2], b[2])};
}

}  // namespace pyre
