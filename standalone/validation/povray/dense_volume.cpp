#include "validation/povray/dense_volume.hpp"

#include "pyre/core/error.hpp"
#include "pyre/medium/grid_medium.hpp"

namespace pyre::povray {

DenseVolume::DenseVolume(int nx_, int ny_, int nz_, const Vec3& world_min_, double voxel_size_m_)
    : nx(nx_), ny(ny_), nz(nz_), world_min(world_min_), voxel_size_m(voxel_size_m_) {
    const std::size_t n = voxel_count();
    Le_r.assign(n, 0.0f);
    Le_g.assign(n, 0.0f);
    Le_b.assign(n, 0.0f);
    sigma_a.assign(n, 0.0f);
}

DenseVolume dense_volume_from(const GridMedium& medium) {
    if (medium.mode() != MediumMode::Rgb || medium.emission_channel_count() != 3)
        throw Error(ErrorKind::InvalidArgument,
                    "POV-Ray export needs an RGB `emission` grid; spectral media are not supported");
    const DenseLattice& lat = medium.lattice();
    const int s = medium.channel_index("sigma_a");
    const int r = medium.channel_index("emission.r");
    const int g = medium.channel_index("emission.g");
    const int b = medium.channel_index("emission.b");
    if (s < 0 || r < 0 || g < 0 || b < 0)
        throw Error(ErrorKind::InvalidArgument,
                    "POV-Ray export: the medium lacks a sigma_a or emission.r/g/b channel");
    const double h = lat.voxel_size_m;
    DenseVolume v(lat.nx, lat.ny, lat.nz, lat.world_origin - Vec3(0.5, 0.5, 0.5) * h, h);
    v.sigma_a_per_density = medium.sigma_a_per_density();
    // Both layouts are x fastest, then y, then z; voxels a sparse medium does not store
    // are zero.
    medium.for_each_voxel([&](int x, int y, int z, const float* src) {
        const std::size_t i = (std::size_t(z) * std::size_t(v.ny) + std::size_t(y)) * std::size_t(v.nx) + std::size_t(x);
        v.sigma_a[i] = src[s];
        v.Le_r[i] = src[r];
        v.Le_g[i] = src[g];
        v.Le_b[i] = src[b];
    });
    return v;
}

}  // namespace pyre::povray
