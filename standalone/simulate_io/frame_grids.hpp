#pragma once
// A simulated frame as OpenVDB grids.
#include "sim/fire_solver.hpp"

#include <openvdb/openvdb.h>

namespace pyre {

// The frame's grids (sparse: active voxels only), named and typed as in
// docs/simulator.md, "Output grids": density (σa itself, sim::kSigmaAPerDensityPerM),
// temperature (K), fuel (−φ, metres, negative in the blue core: OpenVDB's level-set
// sign), flame (0-1), vel (vec3s, m/s). Transforms put voxel centres at
// (index + 1/2) × voxel size from the domain origin.
openvdb::GridPtrVec frame_grids(const sim::FrameOutput& frame);

}  // namespace pyre
