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
    m.products_speed_m_per_s = float(s.rho_fuel_kg_per_m3 / s.rho_hot_kg_per_m3 * s.flame_speed_m_per_s);
    m.soot_yield_per_s = float(s.soot_yield_per_s);
    m.soot_decay_per_s = float(s.soot_decay_per_s);
    m.soot_inception_m = float(s.soot_inception_length_m());
    m.sigma_a_soot_per_m = float(s.sigma_a_soot_per_m);
    m.sigma_a_hot_gas_per_m = float(s.sigma_a_hot_gas_per_m);
    m.low_oxygen_smoke = s.low_oxygen_smoke;
    return m;
}

void update_combustion(const Field3& phi, Field3& T_K, Field3& soot, const CombustionModel& m, float dt_s) {
    const Dims d = T_K.dims();
    const float h = T_K.h_m();
    const float soot_keep = m.low_oxygen_smoke ? 1.0f : std::exp(-m.soot_decay_per_s * dt_s);
    const float rise_m = m.rise_length_m(h);
    const float curve_reach_m = rise_m + m.products_speed_m_per_s * dt_s;
    const int r = d.nx / phi.dims().nx;  // scalar up-res
#pragma omp parallel for schedule(static) if (parallel_worth(d.count()))
    for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j)
            for (int i = 0; i < d.nx; ++i) {
                const std::size_t n = T_K.index(i, j, k);
                // Untouched air beyond the curve's reach stays as it is (phi is a distance:
                // a sample inside this velocity cell is at most phi + 2 h there).
                if (T_K[n] == m.T_air_K && soot[n] == 0.0f &&
                    phi(i / r, j / r, k / r) < -(curve_reach_m + 2.0f * phi.h_m()))
                    continue;
                const float x = (float(i) + 0.5f) * h, y = (float(j) + 0.5f) * h, z = (float(k) + 0.5f) * h;
                const float behind_m = -phi.sample(x, y, z);
                if (behind_m < 0.0f) {  // fuel: cold, no soot
                    T_K[n] = m.T_air_K;
                    soot[n] = 0.0f;
                    continue;
                }
                float T = T_K[n];
                if (behind_m < curve_reach_m) {
                    T = std::max(T, m.curve_temperature_K(behind_m, rise_m));
                } else {
                    const float f = m.heat_fraction(T);
                    T = std::max(m.T_air_K, T - dt_s * m.c_T_K_per_s * f * f * f * f);
                }
                T_K[n] = T;
                // Soot: produced in burning gas (or, low-oxygen, all hot gas) from the
                // inception distance on, then decays.
                const float burning = (m.low_oxygen_smoke ? m.heat_fraction(T) : m.flame(T)) *
                                      m.soot_onset(behind_m);
                soot[n] = soot[n] * soot_keep + dt_s * m.soot_yield_per_s * burning;
            }
}

}  // namespace pyre::sim
