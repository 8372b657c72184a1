#pragma once
// The blue core's level set phi (Nguyen02 Sec. 4.1): signed distance in metres,
// phi > 0 in the fuel, cell centred on the velocity grid. It moves with
// w = u_f + S n (n = grad phi / |grad phi|, into the fuel), i.e. the front burns into
// the fuel at the flame speed S relative to the fuel's own velocity u_f.
#include "sim/mac_grid.hpp"

#include <cstdint>
#include <vector>

namespace pyre::sim {

// phi_out(x) = phi(x - dt w(x)), w = u_fuel(x) + S n(x) (semi-Lagrangian, Nguyen02 Eq. 3).
// u_fuel is the fuel velocity on every face (ghost values on the hot side).
// n: phi's unit normals (level_set_normals, 0 beyond the band).
void advect_level_set(const Field3& phi, const std::array<Field3, 3>& n, const MacGrid& u_fuel, float S_m_per_s,
                      float dt_s, Field3& phi_out);

// Reinitialises phi to a signed distance within band_m of the front (first-order fast
// sweeping, Zhao 2005, on the bounding box of the band); |phi| is clamped to band_m
// beyond it. Cells next to the front keep their distance from the linearly
// interpolated zero crossing.
struct ReinitialiseWorkspace {
    std::vector<float> dist;
    std::vector<std::uint8_t> frozen;
};
void reinitialise(Field3& phi, float band_m, ReinitialiseWorkspace& workspace);
void reinitialise(Field3& phi, float band_m);

}  // namespace pyre::sim
