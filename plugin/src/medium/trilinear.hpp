#pragma once
// The one trilinear kernel over a medium's lattice (cell-centred voxels,
// clamp-to-edge), shared by GridMedium::sample, the C ABI and the marcher's inner loop,
// in both layouts: the eight corners of a sample are found in the dense lattice
// (DenseCorners) or in one brick of the sparse one (SparseCorners), at fixed offsets
// from the first, and interpolated by the same arithmetic. NC is the channel count when
// known at compile time (0: use the lattice's channel_count).
#include "pyre/medium/grid_medium.hpp"
#include "medium/sparse_lattice.hpp"

#include <cmath>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace pyre::detail {

// Index-space position q = (p − origin)/h of a world point, as floats.
struct LatticeFrame {
    float ox, oy, oz;  // world_origin
    float inv_h;
    float qmax_x, qmax_y, qmax_z;  // n − 1 per axis
    long sy, sz;                   // voxel strides (in voxels) for y and z
    int nx1, ny1, nz1;             // n − 1 per axis (ints)

    template <class Lattice>  // DenseLattice or SparseLattice: the same box
    explicit LatticeFrame(const Lattice& L)
        : ox(static_cast<float>(L.world_origin.x)), oy(static_cast<float>(L.world_origin.y)),
          oz(static_cast<float>(L.world_origin.z)),
          inv_h(static_cast<float>(1.0 / L.voxel_size_m)),
          qmax_x(static_cast<float>(L.nx - 1)), qmax_y(static_cast<float>(L.ny - 1)),
          qmax_z(static_cast<float>(L.nz - 1)), sy(L.nx), sz(static_cast<long>(L.nx) * L.ny),
          nx1(L.nx - 1), ny1(L.ny - 1), nz1(L.nz - 1) {}
};

// The eight neighbours of index-space q (already inside the widened box, i.e.
// q ∈ [−½, n − ½]) and its weights: the coordinate is clamped to [0, n − 1]
// (clamp-to-edge).
#if defined(__GNUC__)
#define PYRE_TRILINEAR_INLINE [[gnu::always_inline]] inline
#else
#define PYRE_TRILINEAR_INLINE inline
#endif

struct TrilinearCorners {
    const float* p000;
    long dx, dy, dz;  // offsets (in floats) to the +x, +y, +z neighbours
    float wx, wy, wz;
};

// The lower corner voxel (ix, iy, iz) of index-space q, clamped to [0, n − 1] per axis
// (clamp-to-edge), and the weights, into c.
PYRE_TRILINEAR_INLINE void clamp_to_lattice(const LatticeFrame& f, float& qx, float& qy, float& qz, int& ix, int& iy,
                                            int& iz, TrilinearCorners& c) {
    // Plain compares (minss/maxss), not std::fmin's NaN rules (a library call).
    const auto clamp = [](float q, float hi) { return q < 0.0f ? 0.0f : (q > hi ? hi : q); };
    qx = clamp(qx, f.qmax_x);
    qy = clamp(qy, f.qmax_y);
    qz = clamp(qz, f.qmax_z);
    ix = static_cast<int>(qx);
    iy = static_cast<int>(qy);
    iz = static_cast<int>(qz);
    c.wx = qx - static_cast<float>(ix);
    c.wy = qy - static_cast<float>(iy);
    c.wz = qz - static_cast<float>(iz);
}

PYRE_TRILINEAR_INLINE TrilinearCorners trilinear_corners(const float* data, const LatticeFrame& f, int nc,
                                                         float qx, float qy, float qz) {
    TrilinearCorners c;
    int ix, iy, iz;
    clamp_to_lattice(f, qx, qy, qz, ix, iy, iz, c);
    // Keep i0 + 1 inside: at the top edge i0 = n − 2 with weight 1 on i0 + 1.
    const int jx = ix < f.nx1 ? 1 : 0, jy = iy < f.ny1 ? 1 : 0, jz = iz < f.nz1 ? 1 : 0;
    const long base = (iz * f.sz + iy * f.sy + ix) * nc;
    c.dx = static_cast<long>(jx) * nc;
    c.dy = jy * f.sy * nc;
    c.dz = jz * f.sz * nc;
    c.p000 = data + base;
    return c;
}

// The corners in the dense lattice.
class DenseCorners {
public:
    explicit DenseCorners(const DenseLattice& L) : data_(L.data.data()), frame_(L), nc_(L.channel_count) {}
    PYRE_TRILINEAR_INLINE TrilinearCorners operator()(float qx, float qy, float qz) const {
        return trilinear_corners(data_, frame_, nc_, qx, qy, qz);
    }
    const LatticeFrame& frame() const { return frame_; }

private:
    const float* data_;
    LatticeFrame frame_;
    int nc_;
};

// The corners in the sparse lattice: the brick holding the lower corner (the zero
// brick where none is stored), remembered from the last sample, since a ray's samples
// stay in one brick for several steps. Not thread safe: one per ray or thread.
class SparseCorners {
public:
    explicit SparseCorners(const SparseLattice& L)
        : L_(L), frame_(L), nc_(L.channel_count), ax_(L.align[0]), ay_(L.align[1]), az_(L.align[2]) {}
    PYRE_TRILINEAR_INLINE TrilinearCorners operator()(float qx, float qy, float qz) {
        TrilinearCorners c;
        int ix, iy, iz;
        clamp_to_lattice(frame_, qx, qy, qz, ix, iy, iz, c);
        // At the box's top face the weight on i + 1 is 0: the brick's +1 layer (0
        // outside the box) is read with weight 0, as the dense lattice reads voxel i twice.
        const int gx = ix + ax_, gy = iy + ay_, gz = iz + az_;
        constexpr int shift = SparseLattice::log2_brick, m = SparseLattice::brick_voxels - 1;
        const int bx = gx >> shift, by = gy >> shift, bz = gz >> shift;
        if (bx != bx_ || by != by_ || bz != bz_) {
            brick_ = L_.brick_data(L_.brick_at(bx, by, bz));
            bx_ = bx;
            by_ = by;
            bz_ = bz;
        }
        constexpr int S = SparseLattice::stored_side;
        c.p000 = brick_ + static_cast<long>(((gz & m) * S + (gy & m)) * S + (gx & m)) * nc_;
        c.dx = nc_;
        c.dy = static_cast<long>(S) * nc_;
        c.dz = static_cast<long>(S * S) * nc_;
        return c;
    }
    const LatticeFrame& frame() const { return frame_; }

private:
    const SparseLattice& L_;
    LatticeFrame frame_;
    int nc_;
    int ax_, ay_, az_;
    int bx_ = -1, by_ = -1, bz_ = -1;
    const float* brick_ = nullptr;
};

#if defined(__SSE2__)
// All four channels of a 4-channel lattice at once: the same seven lerps per channel.
inline __m128 trilinear4(const TrilinearCorners& c) {
    const __m128 vx = _mm_set1_ps(c.wx), vy = _mm_set1_ps(c.wy), vz = _mm_set1_ps(c.wz);
    const auto lerp = [](__m128 a, __m128 b, __m128 w) {
        return _mm_add_ps(a, _mm_mul_ps(w, _mm_sub_ps(b, a)));
    };
    const float* p000 = c.p000;
    const float* p010 = p000 + c.dy;
    const float* p001 = p000 + c.dz;
    const float* p011 = p001 + c.dy;
    const __m128 c00 = lerp(_mm_loadu_ps(p000), _mm_loadu_ps(p000 + c.dx), vx);
    const __m128 c10 = lerp(_mm_loadu_ps(p010), _mm_loadu_ps(p010 + c.dx), vx);
    const __m128 c01 = lerp(_mm_loadu_ps(p001), _mm_loadu_ps(p001 + c.dx), vx);
    const __m128 c11 = lerp(_mm_loadu_ps(p011), _mm_loadu_ps(p011 + c.dx), vx);
    return lerp(lerp(c00, c10, vy), lerp(c01, c11, vy), vz);
}
#endif

// Trilinear interpolation between the corners k: nc channels to out.
template <int NC>
PYRE_TRILINEAR_INLINE void trilinear_from(const TrilinearCorners& k, int nc_runtime, float* out) {
    const int nc = NC > 0 ? NC : nc_runtime;
#if defined(__SSE2__)
    if constexpr (NC == 4) {
        _mm_storeu_ps(out, trilinear4(k));
        return;
    }
#endif
    const float* p000 = k.p000;
    const float* p100 = p000 + k.dx;
    const float* p010 = p000 + k.dy;
    const float* p110 = p010 + k.dx;
    const float* p001 = p000 + k.dz;
    const float* p101 = p001 + k.dx;
    const float* p011 = p001 + k.dy;
    const float* p111 = p011 + k.dx;
    const auto lerp = [](float a, float b, float w) { return a + w * (b - a); };
    for (int c = 0; c < nc; ++c) {
        const float c00 = lerp(p000[c], p100[c], k.wx), c10 = lerp(p010[c], p110[c], k.wx);
        const float c01 = lerp(p001[c], p101[c], k.wx), c11 = lerp(p011[c], p111[c], k.wx);
        out[c] = lerp(lerp(c00, c10, k.wy), lerp(c01, c11, k.wy), k.wz);
    }
}

// Trilinear interpolation at index-space q of the dense lattice (see trilinear_corners).
template <int NC>
inline void trilinear_index(const float* data, const LatticeFrame& f, int nc_runtime, float qx,
                            float qy, float qz, float* out) {
    const int nc = NC > 0 ? NC : nc_runtime;
    trilinear_from<NC>(trilinear_corners(data, f, nc, qx, qy, qz), nc, out);
}

}  // namespace pyre::detail
