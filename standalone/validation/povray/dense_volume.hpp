#pragma once
// The fields POV-Ray's df3 files hold: emission R, G, B and σa on one dense,
// cell-centred lattice, x fastest. Taken from the GridMedium the marcher renders, so
// both renderers see the same resampled voxels (active bounding box of `emission` and
// `density`, uniform voxels).
#include "pyre/core/vec3.hpp"

#include <cstddef>
#include <vector>

namespace pyre {
class GridMedium;
}

namespace pyre::povray {

// Voxel (i, j, k) has its centre at world_min + (i + ½, j + ½, k + ½) · voxel_size_m:
// the lattice spans exactly [world_min, world_max()], the active voxels widened by
// half a voxel, sampled trilinearly with clamp-to-edge inside and zero outside.
struct DenseVolume {
    int nx = 0, ny = 0, nz = 0;
    Vec3 world_min;
    double voxel_size_m = 1.0;
    // Emitted radiance per metre, in the emission's colour space (scene-linear).
    std::vector<float> Le_r, Le_g, Le_b;
    // Absorption coefficient per metre (density × sigma_a_per_density).
    std::vector<float> sigma_a;
    double sigma_a_per_density = 1.0;  // 1/m, recorded in the scene's comment

    // An nx × ny × nz volume of zeros.
    DenseVolume(int nx_, int ny_, int nz_, const Vec3& world_min_, double voxel_size_m_);
    DenseVolume() = default;

    std::size_t voxel_count() const { return std::size_t(nx) * ny * nz; }
    std::size_t offset(int i, int j, int k) const {
        return std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * k);
    }
    Vec3 world_max() const { return world_min + Vec3(nx, ny, nz) * voxel_size_m; }
    // World position of voxel (i, j, k)'s centre.
    Vec3 voxel_centre(int i, int j, int k) const {
        return world_min + Vec3(i + 0.5, j + 0.5, k + 0.5) * voxel_size_m;
    }
};

// The medium's dense cache split into the four fields. Throws pyre::Error
// (InvalidArgument) for a spectral medium: POV-Ray media carry RGB only.
DenseVolume dense_volume_from(const GridMedium& medium);

}  // namespace pyre::povray
