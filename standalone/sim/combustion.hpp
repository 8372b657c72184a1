#pragma once
// Combustion products (Nguyen02 Sec. 4.3): time since reaction Y, temperature and
// soot on the scalar grid; the emitting medium's absorption coefficient.
#include "sim/mac_grid.hpp"
#include "sim/scene.hpp"

namespace pyre::sim {

struct CombustionModel {
    float T_air_K = 300.0f, T_ignition_K = 1000.0f, T_max_K = 2000.0f;
    float rise_time_s = 0.02f;        // temperature curve: T_ignition -> T_max
    float c_T_K_per_s = 3000.0f;      // cooling constant
    float k_per_s = 1.0f;             // Y decay rate: Y_t = -u.grad Y - k
    float soot_yield_per_s = 1.0f, soot_decay_per_s = 0.2f;
    float sigma_a_soot_per_m = 20.0f, sigma_a_hot_gas_per_m = 2.0f;
    bool low_oxygen_smoke = false;

    static CombustionModel from(const Scene& scene);

    // Time since the gas crossed the front, from Y (Y = 1 at the front).
    float time_since_reaction_s(float Y) const { return (1.0f - Y) / k_per_s; }
    // Temperature curve near the front: linear rise T_ignition -> T_max over rise_time_s.
    float curve_temperature_K(float t_s) const {
        return T_ignition_K + (T_max_K - T_ignition_K) * std::min(1.0f, t_s / rise_time_s);
    }
    // (T - T_air)/(T_max - T_air) clamped to [0, 1].
    float heat_fraction(float T_K) const {
        return std::clamp((T_K - T_air_K) / (T_max_K - T_air_K), 0.0f, 1.0f);
    }
    // The medium's absorption (= emission) coefficient: soot plus hot gas (1/m).
    float sigma_a_per_m(float soot, float T_K) const {
        return sigma_a_soot_per_m * soot + sigma_a_hot_gas_per_m * heat_fraction(T_K);
    }
    // Reaction indicator 0-1 for the `flame` grid.
    float flame(float T_K) const {
        return std::clamp((T_K - T_ignition_K) / (T_max_K - T_ignition_K), 0.0f, 1.0f);
    }
};

// One step of the source terms after advection: in the fuel (phi > 0, sampled from
// the velocity grid's level set) Y = 1, T = T_air; in the products Y decays at k,
// T follows the curve while t < rise_time (and in the step that crosses it) and then cools by
// c_T ((T - T_air)/(T_max - T_air))^4 (Nguyen02 Eq. 8); soot is produced at the yield
// rate in burning gas and decays.
void update_combustion(const Field3& phi, Field3& Y, Field3& T_K, Field3& soot, const CombustionModel& model,
                       float dt_s);

}  // namespace pyre::sim
