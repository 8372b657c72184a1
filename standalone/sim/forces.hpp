#pragma once
// Body forces on the MAC velocity: buoyancy and vorticity confinement.
#include "sim/mac_grid.hpp"

namespace pyre::sim {

// Nguyen02 Eq. 9: f = alpha (T - T_air) upwards (+y), T on the velocity grid's cells.
void add_buoyancy(MacGrid& u, const Field3& T_K, float alpha_m_per_s2_K, float T_air_K, float dt_s);

// Vorticity confinement (Fedkiw, Stam & Jensen 2001; Nguyen02 Eq. 10):
// f = eps h (N x omega), N = grad|omega| / |grad|omega||, eps per phase by phi's sign.
struct VorticityWorkspace {
    std::array<Field3, 3> vel, omega, force;
    Field3 omega_len;
};
void add_vorticity_confinement(MacGrid& u, const Field3& phi, float eps_fuel, float eps_hot, float dt_s,
                               VorticityWorkspace& workspace);

}  // namespace pyre::sim
