#pragma once
// Test volumes for the render tests: dense lattices with known fields and a 1-D
// reference integrator in double precision, independent of the marcher.
#include "pyre/medium/grid_medium.hpp"

#include <cmath>
#include <functional>
#include <vector>

namespace pyre::test {

// σa and RGB emission at lattice voxel (x, y, z).
struct Voxel {
    float sigma_a, r, g, b;
};
using VoxelFn = std::function<Voxel(int x, int y, int z)>;

inline DenseLattice make_lattice(int nx, int ny, int nz, double h, const Vec3& origin,
                                 const VoxelFn& fn) {
    DenseLattice L;
    L.nx = nx;
    L.ny = ny;
    L.nz = nz;
    L.channel_count = 4;
    L.voxel_size_m = h;
    L.world_origin = origin;
    L.data.resize(static_cast<std::size_t>(nx) * ny * nz * 4);
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x) {
                const Voxel v = fn(x, y, z);
                float* d = L.data.data() + L.voxel_index(x, y, z) * 4;
                d[0] = v.sigma_a;
                d[1] = v.r;
                d[2] = v.g;
                d[3] = v.b;
            }
    return L;
}

inline GridMedium rgb_medium(int nx, int ny, int nz, double h, const Vec3& origin,
                             const VoxelFn& fn) {
    return GridMedium::from_lattice(make_lattice(nx, ny, nz, h, origin, fn),
                                    {"sigma_a", "emission.r", "emission.g", "emission.b"},
                                    "lin_rec709");
}

// The clamp-to-edge linear interpolant of samples v_i at s_i = i·h (i = 0..n−1) over
// s ∈ [−h/2, (n − ½)h]: what the medium's trilinear sampling is along an axis.
inline double piecewise_linear(const std::vector<double>& v, double h, double s) {
    const double q = std::fmin(std::fmax(s / h, 0.0), double(v.size() - 1));
    const std::size_t i = std::min(static_cast<std::size_t>(q), v.size() >= 2 ? v.size() - 2 : 0);
    if (v.size() == 1) return v[0];
    const double w = q - double(i);
    return v[i] * (1.0 - w) + v[i + 1] * w;
}

// L = ∫₀ᴰ e(s) exp(−∫₀ˢ σa) ds by composite Simpson in double (fine enough that its
// own error is far below the tolerances tested).
inline double reference_radiance(const std::function<double(double)>& sigma_a,
                                 const std::function<double(double)>& e, double s0, double s1,
                                 int intervals = 200000) {
    const double ds = (s1 - s0) / intervals;
    double tau = 0.0, L = 0.0;
    // Integrate both with Simpson on pairs of sub-intervals.
    auto f = [&](double s, double t) { return e(s) * std::exp(-t); };
    double s = s0;
    for (int k = 0; k < intervals; ++k, s += ds) {
        const double sm = s + 0.5 * ds, se = s + ds;
        const double tau_m = tau + ds / 24.0 * (5.0 * sigma_a(s) + 8.0 * sigma_a(sm) - sigma_a(se));
        const double tau_e = tau + ds / 6.0 * (sigma_a(s) + 4.0 * sigma_a(sm) + sigma_a(se));
        L += ds / 6.0 * (f(s, tau) + 4.0 * f(sm, tau_m) + f(se, tau_e));
        tau = tau_e;
    }
    return L;
}

}  // namespace pyre::test
