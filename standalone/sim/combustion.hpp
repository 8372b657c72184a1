#pragma once
// Combustion products (Nguyen02 Sec. 4.3): temperature and soot on the scalar grid;
// the emitting medium's absorption coefficient.
#include "sim/mac_grid.hpp"
#include "sim/scene.hpp"

namespace pyre::sim {

// The temperature rise behind the front spans at least this many scalar voxels: a
// rise resolved by fewer voxels leaves the luminous sheet round the blue core a few
// voxels thick with neighbours an order of magnitude apart in emission (a speckled
// base); the 10-90 % rise of a linear ramp this long is 0.8 of it, under 6 voxels.
inline constexpr float kMinRiseVoxels = 6.0f;

struct CombustionModel {
    float T_air_K = 300.0f, T_ignition_K = 1000.0f, T_max_K = 2000.0f;
    float rise_time_s = 0.02f;        // temperature curve: T_ignition -> T_max
    float c_T_K_per_s = 3000.0f;      // cooling constant
    float products_speed_m_per_s = 0; // (rho_f/rho_h) S: how fast products leave the front
    float soot_yield_per_s = 1.0f, soot_decay_per_s = 0.2f;
    float soot_inception_m = 0.0f;    // burnt gas makes no soot nearer the front than this
    float sigma_a_soot_per_m = 20.0f, sigma_a_hot_gas_per_m = 2.0f;
    bool low_oxygen_smoke = false;

    static CombustionModel from(const Scene& scene);

    // Distance behind the front over which T rises from T_ignition to T_max: the
    // distance the products travel in rise_time_s, at least kMinRiseVoxels voxels of h.
    float rise_length_m(float h_m) const {
        return std::max(products_speed_m_per_s * rise_time_s, kMinRiseVoxels * h_m);
    }
    // Temperature curve near the front (Nguyen02 Fig. 5), as a function of the
    // distance d behind the front: linear rise T_ignition -> T_max over rise_length.
    float curve_temperature_K(float d_m, float rise_length_m) const {
        return T_ignition_K + (T_max_K - T_ignition_K) * std::min(1.0f, d_m / rise_length_m);
    }
    // (T - T_air)/(T_max - T_air) clamped to [0, 1].
    float heat_fraction(float T_K) const {
        return std::clamp((T_K - T_air_K) / (T_max_K - T_air_K), 0.0f, 1.0f);
    }
    // The medium's absorption (= emission) coefficient: soot plus hot gas (1/m).
    float sigma_a_per_m(float soot, float T_K) const {
        return sigma_a_soot_per_m * soot + sigma_a_hot_gas_per_m * heat_fraction(T_K);
    }
    // Share 0-1 of the full soot yield at distance d behind the front: none nearer than
    // the inception length, all of it from there on.
    float soot_onset(float d_m) const { return d_m < soot_inception_m ? 0.0f : 1.0f; }
    // Reaction indicator 0-1 for the `flame` grid.
    float flame(float T_K) const {
        return std::clamp((T_K - T_ignition_K) / (T_max_K - T_ignition_K), 0.0f, 1.0f);
    }
};

// One step of the source terms after advection, with the distance to the front
// d = -phi sampled (trilinear) at each scalar cell: in the fuel (phi > 0) T = T_air and
// no soot; within the rise length behind the front (and the step's travel past it, so
// that fast products get the curve at least once) T = max(T, curve(d)); further out
// T cools by c_T ((T - T_air)/(T_max - T_air))^4 (Nguyen02 Eq. 8). Soot is produced at
// the yield rate in burning gas from soot_inception_m behind the front on
// (none nearer: the blue base of a gas flame is soot-free), and decays.
void update_combustion(const Field3& phi, Field3& T_K, Field3& soot, const CombustionModel& model, float dt_s);

}  // namespace pyre::sim
