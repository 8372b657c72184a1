#pragma once
// The fire simulator of Nguyen, Fedkiw & Jensen 2002: fuel and hot products as two
// incompressible gases separated by a level-set reaction front, coupled by the ghost
// fluid method, on a staggered MAC grid.
#include "sim/diagnostics.hpp"
#include "sim/scene.hpp"

#include <openvdb/openvdb.h>

#include <iosfwd>
#include <memory>

namespace pyre::sim {

// What one frame's sub-steps did, for logs and benchmarks.
// The solver's `density` is the absorption coefficient itself (soot plus the hot-gas
// term, docs/simulator.md "Output grids"): σa = density × this, in 1/m.
inline constexpr double kSigmaAPerDensityPerM = 1.0;

struct StepStats {
    int substeps = 0;
    int pressure_iterations_max = 0;   // MGPCG iterations, worst sub-step
    double pressure_residual_max = 0;  // relative residual reached, worst sub-step
    double max_speed_m_per_s = 0;      // incl. the expansion speed
};

class FireSolver {
public:
    explicit FireSolver(const Scene& scene);
    ~FireSolver();
    FireSolver(const FireSolver&) = delete;
    FireSolver& operator=(const FireSolver&) = delete;

    // Advances one frame (1/fps seconds) in CFL-limited sub-steps. Throws
    // pyre::Error(ErrorKind::Numerical) naming the frame, field and cell on NaN/Inf
    // or a CFL blow-up; the state of the last completed frame is then unchanged
    // or must not be written.
    StepStats advance_frame();

    int frames_done() const;
    double time_s() const;
    const Scene& scene() const;

    // The current frame's grids (sparse: active voxels only), named and typed as in
    // docs/simulator.md, "Output grids": density, temperature (K), fuel (level set, metres, negative in
    // the blue core), flame (0-1), vel (vec3s, m/s). Transforms put voxel centres at
    // (index + 1/2) * voxel size from the domain origin.
    openvdb::GridPtrVec output_grids() const;

    // The current frame's dense fields (valid until the next advance_frame or load_state).
    FrameFields fields() const;

    // The complete solver state, so that load_state + advance_frame continues bitwise
    // identically to an uninterrupted run (same thread count).
    void save_state(std::ostream& out) const;
    void load_state(std::istream& in);

private:
    struct State;
    std::unique_ptr<State> state_;
};

}  // namespace pyre::sim
