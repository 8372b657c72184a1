#pragma once
// What `pyre simulate` writes for each frame: the solver's grids checked for NaN/Inf,
// the emission baked from its temperature and density (σa, soot plus the hot-gas
// term) by the colour pipeline with one adapting white for the whole sequence, the
// reaction sheet's chemiluminescence from `fuel` (`emission_core`, added to the band
// grids; docs/blue_core.md), the `velocity`
// alias of `vel`, and the file metadata of docs/simulator.md ("Output grids"), written atomically.
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/bake/emission_baker.hpp"
#include "sim/scene.hpp"

#include <openvdb/openvdb.h>

#include <cstdint>
#include <memory>
#include <string>

namespace pyre::cli {

// The adapting white of a simulated sequence, fixed before the first frame so that
// frames can be written as they finish and a resumed run bakes identically: the
// scene's `output.adapt_white_K`, or when 0 a black body at 1.5 x T_max_K (3000 K
// for T_max = 2000 K), clamped to [1000, 25000] K.
double sequence_adapting_white_K(const sim::Scene& scene);

// DIR/fire.%04d.vdb
std::string frame_path(const std::string& dir, int frame);

// Throws pyre::Error(Numerical) naming the frame, grid, voxel and world position of
// the first NaN or Inf among the active values of `grids`.
void require_finite(const openvdb::GridPtrVec& grids, int frame);

// The peak memory of `pyre simulate` on `scene`: the process itself (its libraries and
// the OCIO config, about 56 MiB), the solver's arrays (FireSolver::state_bytes), and
// per velocity cell 94 bytes more (boundary, prescribed velocities, the frame's dense
// output and velocity grid, checkpoint buffers), per scalar cell 24 (the frame's dense
// output, and its sparse grids and baked emission as the flame fills the domain).
// Measured against peak RSS at 16 to 64 cells across, 8 and 24 frames: within -16 % and
// +11 % (docs/reliability.md, "Memory"; tests/cli/test_memory_cli.cpp).
std::uint64_t simulate_memory_bytes(const sim::Scene& scene);

class FrameWriter {
public:
    FrameWriter(const sim::Scene& scene, const ColourPipeline& pipeline, double adapting_white_K);

    // Turns the solver's grids of `frame` into the written set (see above) and
    // writes them to `path` atomically. Throws pyre::Error(Numerical) on NaN/Inf.
    void write(const std::string& path, int frame, double time_s, const openvdb::GridPtrVec& solver_grids) const;

    // The grids and metadata `write` would write, without writing.
    openvdb::GridPtrVec frame_grids(int frame, const openvdb::GridPtrVec& solver_grids) const;
    openvdb::MetaMap frame_metadata(int frame, double time_s) const;

    double adapting_white_K() const { return adapting_white_K_; }

private:
    const sim::Scene& scene_;
    double adapting_white_K_;
    std::string scene_toml_;
    std::unique_ptr<EmissionBaker> baker_;
};

}  // namespace pyre::cli
