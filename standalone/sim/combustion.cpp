#include "sim/combustion.hpp"

#include <cmath>

namespace pyre::sim {

CombustionModel CombustionModel::from(const Scene& s) {
    CombustionModel m;
    m.T_air_K = float(s.T_air_K);
    m.T_ignition_K = float(s.T_ignition_K);
    m.T_max_K = float(s.T_max_K);
    m.rise_time_s = float(std::max(s.temperature_curve.rise_time_s, 1e-6));
    m.c_T_K_per_s = float(s.cooling_c_T_per_s);
    m.soot_yield_per_s = float(s.soot_yield_per_s);
    m.soot_decay_per_s = float(s.soot_decay_per_s);
    m.sigma_a_soot_per_m = float(s.sigma_a_soot_per_m);
    m.sigma_a_hot_gas_per_m = float(s.sigma_a_hot_gas_per_m);
    m.low_oxygen_smoke = s.low_oxygen_smoke;
    return m;
}

void update_combustion(const Field3& phi, Field3& Y, Field3& T_K, Field3& soot, const CombustionModel& m,
                       float dt_s) {
    const Dims d = Y.dims();
    const float h = Y.h_m();
    const float soot_keep = m.low_oxygen_smoke ? 1.0f : std::exp(-m.soot_decay_per_s * dt_s);
    const int r = d.nx / phi.dims().nx;  // scalar up-res
#pragma omp parallel for schedule(static) if (parallel_worth(d.count()))
    for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j)
            for (int i = 0; i < d.nx; ++i) {
                const std::size_t n = Y.index(i, j, k);
                // Untouched air far from the fuel stays as it is (phi is a distance: a
                // sample inside this velocity cell is at most phi + 2 h there).
                if (Y[n] == 0.0f && T_K[n] == m.T_air_K && soot[n] == 0.0f &&
                    phi(i / r, j / r, k / r) < -2.0f * phi.h_m())
                    continue;
                const float x = (float(i) + 0.5f) * h, y = (float(j) + 0.5f) * h, z = (float(k) + 0.5f) * h;
                if (phi.sample(x, y, z) > 0.0f) {
                    Y[n] = 1.0f;
                    T_K[n] = m.T_air_K;
                    continue;
                }
                const float Yn = std::max(0.0f, Y[n] - m.k_per_s * dt_s);
                Y[n] = Yn;
                const float t = m.time_since_reaction_s(Yn);
                float T = T_K[n];
                // The curve is applied at least once to gas that crossed the front within
                // this step, even when the step is longer than the rise time.
                if (Yn > 0.0f && t < m.rise_time_s + dt_s) {
                    T = std::max(T, m.curve_temperature_K(t));
                } else {
                    const float f = m.heat_fraction(T);
                    T = std::max(m.T_air_K, T - dt_s * m.c_T_K_per_s * f * f * f * f);
                }
                T_K[n] = T;
                // Soot: produced in burning gas (or, low-oxygen, all hot gas), then decays.
                const float burning = m.low_oxygen_smoke ? m.heat_fraction(T) : m.flame(T);
                soot[n] = soot[n] * soot_keep + dt_s * m.soot_yield_per_s * burning;
            }
}

}  // namespace pyre::sim
