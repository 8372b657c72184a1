#pragma once
// Procedural validation volumes (scenes/validation/): `emission` (vec3s, radiance per
// metre) and `density` (float) grids over a 1 m cube standing on y = 0, voxel centres at
// (index + ½)·dx from the domain origin.
#include "pyre/core/enum_names.hpp"
#include "pyre/openvdb/grid_io.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace pyre::povray {

enum class SyntheticKind {
    SmoothFire,  // a smooth plume: hot core, red rim, soot above; gradients span many voxels
    TurbulentFire,  // the smooth plume modulated by value noise at 8- and 3-voxel scales
    VoxelNoise,  // independent random values per voxel in a ball: the interpolation worst case
    Constant,    // uniform emission and density filling the cube (analytic: e/σa·(1 − e^{−σa·D}))
};

struct SyntheticSpec {
    SyntheticKind kind = SyntheticKind::SmoothFire;
    int size = 48;                    // voxels along each axis
    double sigma_a_per_density = 3.0; // 1/m, stored as pyre:sigma_a_per_density
    std::uint32_t seed = 1;           // VoxelNoise and TurbulentFire
};

inline constexpr EnumName<SyntheticKind> kSyntheticKindNames[] = {{SyntheticKind::SmoothFire, "smooth-fire"},
                                                                  {SyntheticKind::TurbulentFire, "turbulent-fire"},
                                                                  {SyntheticKind::VoxelNoise, "voxel-noise"},
                                                                  {SyntheticKind::Constant, "constant"}};

// The grids and file metadata of the volume, in memory (VdbFile::path = "<kind>").
VdbFile make_synthetic_volume(const SyntheticSpec& spec);

}  // namespace pyre::povray
