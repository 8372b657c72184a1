#pragma once
// The fire simulator of Nguyen, Fedkiw & Jensen 2002: fuel and hot products as two
// incompressible gases separated by a level-set reaction front, coupled by the ghost
// fluid method, on a staggered MAC grid.
#include "sim/diagnostics.hpp"
#include "sim/scene.hpp"

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <vector>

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

// One frame as written out, on the solver's two lattices, x fastest. Voxel centres sit
// at (index + 1/2) × voxel size from the domain origin.
struct FrameOutput {
    Vec3d origin_m{0.0, 0.0, 0.0};
    Dims scalar_cells;         // the temperature lattice
    double scalar_h_m = 0;
    Dims velocity_cells;       // the velocity (and level-set) lattice
    double velocity_h_m = 0;
    double T_air_K = 0;        // the ambient temperature: the temperature grid's background
    double band_m = 0;         // the level set's narrow band half-width
    std::vector<float> sigma_a_per_m;   // soot plus the hot-gas term (the `density` grid)
    std::vector<float> T_K;             // temperature
    std::vector<float> flame;           // 0-1
    std::vector<float> phi_m;           // Nguyen's level set, > 0 in the fuel (velocity lattice)
    std::vector<Vec3f> velocity_m_per_s;  // cell-centred (velocity lattice)
};

class FireSolver {
public:
    explicit FireSolver(const Scene& scene);
    // The bytes of the solver's arrays for `scene` (its state, workspaces and the
    // multigrid hierarchy), taken from one reservation when it is made.
    static std::uint64_t state_bytes(const Scene& scene);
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

    // The current frame's output fields, dense (docs/simulator.md, "Output grids"); the
    // command line writes them as sparse grids (simulate_io/frame_grids.hpp).
    FrameOutput output() const;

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
