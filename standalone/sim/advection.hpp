#pragma once
// Transport: semi-Lagrangian (or MacCormack) velocity advection with ghost values across
// the front (Nguyen02 Sec. 4.2, Stam 1999), and MacCormack scalar advection with the min/max
// limiter of Selle et al. 2008 on the (possibly finer) scalar grids.
#include "sim/ghost_fluid.hpp"
#include "sim/mac_grid.hpp"

#include <cstdint>
#include <vector>

namespace pyre::sim {

// out = u advected by itself over dt (forward-Euler trace). A face of phase P traces back with, and
// samples, the velocity of its own phase (u_fuel or u_hot: ghost values on the far
// side of the front), so that the jump does not smear into either gas.
void advect_velocity(const MacGrid& u_fuel, const MacGrid& u_hot, const FacePhases& faces, float dt_s,
                     MacGrid& out);

// The same with MacCormack's error correction and the min/max limiter (Selle et al.
// 2008, as for the scalars): second order in smooth flow, so far less numerical
// viscosity (the first-order trace diffuses at about |u| dx / 2). Faces within the
// backward trace's reach of the front (phi, a signed distance) keep the first-order
// value. `forward` is workspace.
void advect_velocity_maccormack(const MacGrid& u_fuel, const MacGrid& u_hot, const FacePhases& faces,
                                const Field3& phi, float dt_s, MacGrid& forward, MacGrid& out);

// Advects every field of `fields` (same dims, cell centred) with u over dt
// (MacCormack with the limiter clamping to the 8 points of the backward sample).
struct ScalarWorkspace {
    std::vector<std::uint8_t> active, dilated;  // per velocity cell
    std::vector<Field3> forward;
    std::vector<std::vector<float>> result;
};
// ambient[f]: the value field f takes in untouched air. Velocity cells whose
// neighbourhood (the step's largest displacement plus a cell) holds only ambient
// values are skipped: advection leaves a uniform region unchanged.
void advect_scalars(const std::vector<Field3*>& fields, const std::vector<float>& ambient, const MacGrid& u,
                    float dt_s, ScalarWorkspace& workspace);

}  // namespace pyre::sim
