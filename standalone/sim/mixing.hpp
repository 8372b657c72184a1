#pragma once
// Turbulent mixing of the products with the entrained air, at scales below the grid's.
#include "sim/mac_grid.hpp"

#include <vector>

namespace pyre::sim {

// dq/dt = kappa lap(q) for each scalar the gas carries (temperature and soot alike: one
// eddy diffusivity kappa in m^2/s, turbulent Prandtl and Schmidt numbers of 1).
// Explicit (forward Euler, 7-point Laplacian, no flux through the domain's faces), in
// as many equal passes as keep kappa dt/h^2 <= 1/6 per pass (the stability limit in
// 3-D). Each pass works on the box of cells that differ from the field's value in
// untouched air, grown by one cell, since a uniform region stays uniform; values that
// end within `negligible` of it are set to it, so the mixed region does not creep over
// the whole domain with vanishing (and, for soot, denormal) values. kappa = 0 leaves
// the fields untouched.
struct MixedScalar {
    Field3* field;
    float ambient;     // the value in untouched air
    float negligible;  // |q - ambient| below this is ambient (0: exact)
};
struct MixingWorkspace {
    std::vector<float> padded;
};
void mix_scalars(const std::vector<MixedScalar>& scalars, float kappa_m2_per_s, float dt_s,
                 MixingWorkspace& workspace);

}  // namespace pyre::sim
