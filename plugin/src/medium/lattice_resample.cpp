#include "medium/lattice_resample.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pyre::detail {

namespace {

// The map's 3×3 part and translation: world = A·index + t.
struct Affine {
    double A[3][3];
    double t[3];
};

Affine affine_of(const VdbGridInfo& g) {
    Affine m;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) m.A[r][c] = g.index_to_world[std::size_t(4 * r + c)];
        m.t[r] = g.index_to_world[std::size_t(4 * r + 3)];
    }
    return m;
}

// index = A⁻¹·(world − t), by cofactors (the decoder checked that det ≠ 0).
struct InverseAffine {
    double B[3][3];
    double t[3];
    explicit InverseAffine(const Affine& m) {
        const auto& A = m.A;
        const double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
                           A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                           A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
        const double k = 1.0 / det;
        B[0][0] = (A[1][1] * A[2][2] - A[1][2] * A[2][1]) * k;
        B[0][1] = (A[0][2] * A[2][1] - A[0][1] * A[2][2]) * k;
        B[0][2] = (A[0][1] * A[1][2] - A[0][2] * A[1][1]) * k;
        B[1][0] = (A[1][2] * A[2][0] - A[1][0] * A[2][2]) * k;
        B[1][1] = (A[0][0] * A[2][2] - A[0][2] * A[2][0]) * k;
        B[1][2] = (A[0][2] * A[1][0] - A[0][0] * A[1][2]) * k;
        B[2][0] = (A[1][0] * A[2][1] - A[1][1] * A[2][0]) * k;
        B[2][1] = (A[0][1] * A[2][0] - A[0][0] * A[2][1]) * k;
        B[2][2] = (A[0][0] * A[1][1] - A[0][1] * A[1][0]) * k;
        for (int r = 0; r < 3; ++r) t[r] = m.t[r];
    }
    std::array<double, 3> index(const std::array<double, 3>& w) const {
        const double d[3] = {w[0] - t[0], w[1] - t[1], w[2] - t[2]};
        std::array<double, 3> q;
        for (int r = 0; r < 3; ++r) q[std::size_t(r)] = B[r][0] * d[0] + B[r][1] * d[1] + B[r][2] * d[2];
        return q;
    }
};

// The lattice voxel centre's world coordinate on axis a (the OpenVDB reader's
// indexToWorld: index · scale + translation).
double centre_m(const AxisLattice& L, int a, int index) {
    return double(index) * L.h_m[std::size_t(a)] + L.origin_m[std::size_t(a)];
}

// A grid's index coordinate on axis a of a world coordinate, for an axis-aligned map
// (worldToIndex: (world − translation) · (1 / scale)).
double axis_index(const VdbGridInfo& g, int a, double world_m) {
    return (world_m - g.world_origin_m[std::size_t(a)]) * (1.0 / g.voxel_size_m[std::size_t(a)]);
}

}  // namespace

std::array<double, 3> voxel_edges_m(const VdbGridInfo& g) {
    if (g.axis_aligned || g.voxel_size_m != std::array<double, 3>{1.0, 1.0, 1.0}) return g.voxel_size_m;
    std::array<double, 3> e;
    for (int c = 0; c < 3; ++c) {
        const double x = g.index_to_world[std::size_t(c)], y = g.index_to_world[std::size_t(4 + c)],
                     z = g.index_to_world[std::size_t(8 + c)];
        e[std::size_t(c)] = std::sqrt(x * x + y * y + z * z);
    }
    return e;
}

bool has_cubic_voxels(const VdbGridInfo& g) {
    const auto& h = g.voxel_size_m;
    return g.axis_aligned && h[0] > 0.0 && std::abs(h[0] - h[1]) <= 1e-6 * h[0] &&
           std::abs(h[0] - h[2]) <= 1e-6 * h[0];
}

AxisLattice lattice_for(const VdbGridInfo& reference) {
    AxisLattice L;
    if (has_cubic_voxels(reference)) {
        L.origin_m = reference.world_origin_m;
        L.h_m = reference.voxel_size_m;
        return L;
    }
    const auto e = voxel_edges_m(reference);
    const double h = std::min({e[0], e[1], e[2]});
    L.h_m = {h, h, h};
    L.origin_m = {reference.index_to_world[3], reference.index_to_world[7], reference.index_to_world[11]};
    return L;
}

bool on_lattice(const VdbGridInfo& g, const AxisLattice& L) {
    return g.axis_aligned && g.voxel_size_m == L.h_m && g.world_origin_m == L.origin_m;
}

VdbIndexBox box_on_lattice(const VdbGridInfo& g, const VdbIndexBox& own, const AxisLattice& L) {
    if (own.empty() || on_lattice(g, L)) return own;
    // The world box of the grid's voxels, each widened by half a voxel.
    std::array<double, 3> lo_m, hi_m;
    if (g.axis_aligned) {
        for (int a = 0; a < 3; ++a) {
            lo_m[std::size_t(a)] = (own.min[std::size_t(a)] - 0.5) * g.voxel_size_m[std::size_t(a)] +
                                   g.world_origin_m[std::size_t(a)];
            hi_m[std::size_t(a)] = (own.max[std::size_t(a)] + 0.5) * g.voxel_size_m[std::size_t(a)] +
                                   g.world_origin_m[std::size_t(a)];
        }
    } else {
        const Affine m = affine_of(g);
        lo_m = {HUGE_VAL, HUGE_VAL, HUGE_VAL};
        hi_m = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
        for (int corner = 0; corner < 8; ++corner) {
            double q[3];
            for (int a = 0; a < 3; ++a)
                q[a] = (corner >> a & 1) ? own.max[std::size_t(a)] + 0.5 : own.min[std::size_t(a)] - 0.5;
            for (int r = 0; r < 3; ++r) {
                const double w = m.A[r][0] * q[0] + m.A[r][1] * q[1] + m.A[r][2] * q[2] + m.t[r];
                lo_m[std::size_t(r)] = std::min(lo_m[std::size_t(r)], w);
                hi_m[std::size_t(r)] = std::max(hi_m[std::size_t(r)], w);
            }
        }
    }
    VdbIndexBox box;
    for (std::size_t a = 0; a < 3; ++a) {
        const auto to_lattice = [&](double w) {
            const double q = (w - L.origin_m[a]) * (1.0 / L.h_m[a]);
            // Beyond the 32-bit index range of a VDB's coordinates (or not finite): a
            // corrupt map, or grids of wildly different sizes.
            if (!(std::abs(q) < 2.0e9))
                throw std::runtime_error("grid '" + g.name + "' lies beyond 2e9 voxels of the medium's lattice " +
                                         "(its map or the first grid's voxel size is corrupt)");
            return q;
        };
        box.min[a] = int(std::floor(to_lattice(lo_m[a]) + 0.5 + 0.5));
        box.max[a] = int(std::floor(to_lattice(hi_m[a]) - 0.5 + 0.5));
    }
    return box;
}

VdbIndexBox source_box(const VdbGridInfo& g, const AxisLattice& L, const LatticeBlock& block,
                       const VdbIndexBox& active) {
    VdbIndexBox box;
    if (active.empty() || block.n[0] <= 0 || block.n[1] <= 0 || block.n[2] <= 0) return box;
    // The index box round the grid coordinates of the block's corner centres (the map
    // is linear, so every centre lies within it), one more voxel up for the trilinear
    // neighbours.
    std::array<double, 3> lo_q{HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi_q{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    const InverseAffine inverse(affine_of(g));
    for (int corner = 0; corner < 8; ++corner) {
        std::array<double, 3> w;
        for (int a = 0; a < 3; ++a) {
            const auto s = std::size_t(a);
            w[s] = centre_m(L, a, block.lo[s] + ((corner >> a & 1) ? block.n[s] - 1 : 0));
        }
        std::array<double, 3> q;
        if (g.axis_aligned) {
            for (int a = 0; a < 3; ++a) q[std::size_t(a)] = axis_index(g, a, w[std::size_t(a)]);
        } else {
            q = inverse.index(w);
        }
        for (std::size_t a = 0; a < 3; ++a) {
            lo_q[a] = std::min(lo_q[a], q[a]);
            hi_q[a] = std::max(hi_q[a], q[a]);
        }
    }
    for (std::size_t a = 0; a < 3; ++a) {
        const double lo = std::max(std::floor(lo_q[a]), double(active.min[a]) - 1.0);
        const double hi = std::min(std::floor(hi_q[a]) + 1.0, double(active.max[a]) + 1.0);
        if (!(lo <= hi)) return VdbIndexBox{};
        box.min[a] = int(lo);
        box.max[a] = int(hi);
    }
    return box;
}

void resample(const VdbGridInfo& g, const SourceValues& source, const AxisLattice& L, const LatticeBlock& block,
              float* dst, std::size_t stride, std::size_t offset, float scale) {
    const int nc = source.components;
    const auto& b = source.box;
    const std::size_t sx = std::size_t(b.max[0] - b.min[0] + 1), sy = std::size_t(b.max[1] - b.min[1] + 1);
    const auto value = [&](int i, int j, int k, int c) {
        if (b.empty() || i < b.min[0] || i > b.max[0] || j < b.min[1] || j > b.max[1] || k < b.min[2] ||
            k > b.max[2])
            return source.outside[std::size_t(c)];
        const std::size_t v =
            (std::size_t(k - b.min[2]) * sy + std::size_t(j - b.min[1])) * sx + std::size_t(i - b.min[0]);
        return source.values[v * std::size_t(nc) + std::size_t(c)];
    };
    // BoxSampler::trilinearInterpolation's order and rounding: a + float((b − a)·w),
    // along z, then y, then x.
    const auto lerp = [](float a, float b, double w) { return a + float(double(b - a) * w); };
    const auto sample = [&](const std::array<double, 3>& q, float* out) {
        // Far outside the source block (or not finite, from a nearly singular map): the
        // value outside, without converting the coordinate to an integer.
        for (std::size_t a = 0; a < 3; ++a)
            if (!(q[a] > double(b.min[a]) - 4.0 && q[a] < double(b.max[a]) + 4.0)) {
                for (int c = 0; c < nc; ++c) out[c] = source.outside[std::size_t(c)] * scale;
                return;
            }
        const int i = int(std::floor(q[0])), j = int(std::floor(q[1])), k = int(std::floor(q[2]));
        const double u = q[0] - i, v = q[1] - j, w = q[2] - k;
        for (int c = 0; c < nc; ++c) {
            const float x0 = lerp(lerp(value(i, j, k, c), value(i, j, k + 1, c), w),
                                  lerp(value(i, j + 1, k, c), value(i, j + 1, k + 1, c), w), v);
            const float x1 = lerp(lerp(value(i + 1, j, k, c), value(i + 1, j, k + 1, c), w),
                                  lerp(value(i + 1, j + 1, k, c), value(i + 1, j + 1, k + 1, c), w), v);
            out[c] = lerp(x0, x1, u) * scale;
        }
    };
    const auto& n = block.n;
    const auto out_at = [&](int x, int y, int z) {
        return dst + ((std::size_t(z) * std::size_t(n[1]) + std::size_t(y)) * std::size_t(n[0]) + std::size_t(x)) *
                         stride +
               offset;
    };
    if (g.axis_aligned) {
        // The grid coordinate of each lattice plane, once per axis.
        std::array<std::vector<double>, 3> q_axis;
        for (int a = 0; a < 3; ++a)
            for (int x = 0; x < n[std::size_t(a)]; ++x)
                q_axis[std::size_t(a)].push_back(axis_index(g, a, centre_m(L, a, block.lo[std::size_t(a)] + x)));
#pragma omp parallel for schedule(static)
        for (int z = 0; z < n[2]; ++z)
            for (int y = 0; y < n[1]; ++y)
                for (int x = 0; x < n[0]; ++x)
                    sample({q_axis[0][std::size_t(x)], q_axis[1][std::size_t(y)], q_axis[2][std::size_t(z)]},
                           out_at(x, y, z));
        return;
    }
    const InverseAffine inverse(affine_of(g));
#pragma omp parallel for schedule(static)
    for (int z = 0; z < n[2]; ++z)
        for (int y = 0; y < n[1]; ++y)
            for (int x = 0; x < n[0]; ++x) {
                const std::array<double, 3> w{centre_m(L, 0, block.lo[0] + x), centre_m(L, 1, block.lo[1] + y),
                                              centre_m(L, 2, block.lo[2] + z)};
                sample(inverse.index(w), out_at(x, y, z));
            }
}

}  // namespace pyre::detail
