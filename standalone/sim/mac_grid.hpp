#pragma once
// Grid storage of the simulator: a dense float field on a box of points, and the
// staggered MAC velocity grid (Harlow & Welch 1965) built from three of them.
//
// Geometry (docs/simulator.md): the velocity grid has n = (nx, ny, nz) cells of size
// dx; cell (i, j, k) covers [i, i+1) x [j, j+1) x [k, k+1) cells from the domain
// origin, its centre at (i + 1/2) dx. The x-velocity u(i, j, k) sits on the face at
// (i, j + 1/2, k + 1/2) dx, i = 0..nx; likewise v and w. A Field3 stores its points
// at (index + offset) * h with offset 1/2 on centred axes and 0 on the face axis.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace pyre::sim {

// Loops over fewer points than this run on one thread: a fork/join costs more
// (and far more on a loaded machine) than the work.
inline constexpr std::size_t kParallelMinPoints = 16384;
inline bool parallel_worth(std::size_t points) { return points >= kParallelMinPoints; }

struct Dims {
    int nx = 0, ny = 0, nz = 0;
    std::size_t count() const { return std::size_t(nx) * std::size_t(ny) * std::size_t(nz); }
    int extent(int axis) const { return axis == 0 ? nx : axis == 1 ? ny : nz; }
    // Index distance between neighbours along `axis` (x fastest).
    std::size_t stride(int axis) const {
        return axis == 0 ? 1 : axis == 1 ? std::size_t(nx) : std::size_t(nx) * std::size_t(ny);
    }
    bool operator==(const Dims& o) const { return nx == o.nx && ny == o.ny && nz == o.nz; }
};

// A box seen along one axis: `outer` blocks of `along` slices of `inner` contiguous
// points (x fastest), so that one pass handles every axis with a unit-stride inner loop.
struct AxisView {
    std::size_t outer, inner;
    int along;
};
inline AxisView view_along(Dims d, int axis) {
    const std::size_t inner = d.stride(axis);
    return {d.count() / (inner * std::size_t(d.extent(axis))), inner, d.extent(axis)};
}

using Vec3f = std::array<float, 3>;

// Dense scalar samples at points (index + offset) * h of a box.
class Field3 {
public:
    Field3() = default;
    Field3(Dims dims, float h_m, Vec3f offset, float value = 0.0f)
        : dims_(dims), h_m_(h_m), offset_(offset), data_(dims.count(), value) {}

    Dims dims() const { return dims_; }
    float h_m() const { return h_m_; }
    Vec3f offset() const { return offset_; }
    std::size_t index(int i, int j, int k) const {
        return std::size_t(i) + std::size_t(dims_.nx) * (std::size_t(j) + std::size_t(dims_.ny) * std::size_t(k));
    }
    float& operator()(int i, int j, int k) { return data_[index(i, j, k)]; }
    float operator()(int i, int j, int k) const { return data_[index(i, j, k)]; }
    float& operator[](std::size_t n) { return data_[n]; }
    float operator[](std::size_t n) const { return data_[n]; }
    std::vector<float>& data() { return data_; }
    const std::vector<float>& data() const { return data_; }
    void fill(float value) { std::fill(data_.begin(), data_.end(), value); }

    // The 8 points and weights of a trilinear sample at index coordinates (gx, gy, gz)
    // (gx = i is the point of index i), clamped to the box; the same for every field of
    // these dims, so several fields can share one.
    struct Stencil {
        std::size_t n;          // index of the lowest corner
        std::size_t di, sj, sk;  // offsets to the corners above it along x, y, z
        float fx, fy, fz;
    };
    Stencil stencil(float gx, float gy, float gz) const {
        Stencil t;
        int i0, j0, k0;
        locate(gx, dims_.nx, i0, t.fx);
        locate(gy, dims_.ny, j0, t.fy);
        locate(gz, dims_.nz, k0, t.fz);
        t.di = dims_.nx > 1 ? 1 : 0;
        t.sj = dims_.ny > 1 ? std::size_t(dims_.nx) : 0;
        t.sk = dims_.nz > 1 ? std::size_t(dims_.nx) * std::size_t(dims_.ny) : 0;
        t.n = index(i0, j0, k0);
        return t;
    }
    float interpolate(const Stencil& t) const {
        const float* p = data_.data() + t.n;
        const float c00 = p[0] + t.fx * (p[t.di] - p[0]);
        const float c10 = p[t.sj] + t.fx * (p[t.sj + t.di] - p[t.sj]);
        const float c01 = p[t.sk] + t.fx * (p[t.sk + t.di] - p[t.sk]);
        const float c11 = p[t.sj + t.sk] + t.fx * (p[t.sj + t.sk + t.di] - p[t.sj + t.sk]);
        const float c0 = c00 + t.fy * (c10 - c00);
        const float c1 = c01 + t.fy * (c11 - c01);
        return c0 + t.fz * (c1 - c0);
    }
    // The min and max of the 8 points interpolate(t) weighs.
    void range(const Stencil& t, float& lo, float& hi) const {
        const float* p = data_.data() + t.n;
        const float v[8] = {p[0],    p[t.di],        p[t.sj],        p[t.sj + t.di],
                            p[t.sk], p[t.sk + t.di], p[t.sj + t.sk], p[t.sj + t.sk + t.di]};
        lo = *std::min_element(v, v + 8);
        hi = *std::max_element(v, v + 8);
    }
    // Trilinear sample in index coordinates.
    float sample_index(float gx, float gy, float gz) const { return interpolate(stencil(gx, gy, gz)); }
    // Trilinear sample at a position in metres from the domain origin, clamped to the
    // box of sample points.
    float sample(float x_m, float y_m, float z_m) const {
        const float inv_h = 1.0f / h_m_;
        return sample_index(x_m * inv_h - offset_[0], y_m * inv_h - offset_[1], z_m * inv_h - offset_[2]);
    }

    // Derivative along `axis` at point (i, j, k), per metre: central, one sided at the
    // box's edges, 0 across a box one point wide.
    float centred_derivative(int i, int j, int k, int axis) const {
        const int q = axis == 0 ? i : axis == 1 ? j : k, n = dims_.extent(axis);
        const std::size_t c = index(i, j, k), s = dims_.stride(axis);
        const std::size_t lo = q > 0 ? c - s : c, hi = q < n - 1 ? c + s : c;
        const int span = int(q > 0) + int(q < n - 1);
        if (span == 0) return 0.0f;
        return (data_[hi] - data_[lo]) / (float(span) * h_m_);
    }

private:
    // Lower index (so that index + 1 is valid when n > 1) and fraction, clamped.
    static void locate(float g, int n, int& i0, float& f) {
        if (n <= 1) { i0 = 0; f = 0.0f; return; }
        g = std::clamp(g, 0.0f, float(n - 1));
        i0 = std::min(int(g), n - 2);
        f = g - float(i0);
    }

    Dims dims_{};
    float h_m_ = 1.0f;
    Vec3f offset_{0.5f, 0.5f, 0.5f};
    std::vector<float> data_;
};

// Staggered velocity: u on x-faces, v on y-faces, w on z-faces (m/s).
class MacGrid {
public:
    MacGrid() = default;
    MacGrid(Dims cells, float dx_m);

    Dims cells() const { return cells_; }
    float dx_m() const { return dx_m_; }
    Field3& component(int axis) { return uvw_[axis]; }
    const Field3& component(int axis) const { return uvw_[axis]; }

    // Velocity at a position in metres from the domain origin (trilinear per component).
    Vec3f velocity_at(float x_m, float y_m, float z_m) const {
        return {uvw_[0].sample(x_m, y_m, z_m), uvw_[1].sample(x_m, y_m, z_m), uvw_[2].sample(x_m, y_m, z_m)};
    }
    // Velocity at the centre of cell (i, j, k): the mean of its two faces per axis.
    Vec3f cell_centred(int i, int j, int k) const {
        return {0.5f * (uvw_[0](i, j, k) + uvw_[0](i + 1, j, k)), 0.5f * (uvw_[1](i, j, k) + uvw_[1](i, j + 1, k)),
                0.5f * (uvw_[2](i, j, k) + uvw_[2](i, j, k + 1))};
    }
    float max_abs() const;

private:
    Dims cells_{};
    float dx_m_ = 1.0f;
    std::array<Field3, 3> uvw_;
};

// Dims of the faces normal to `axis` for a grid of `cells`.
inline Dims face_dims(Dims cells, int axis) {
    Dims d = cells;
    (axis == 0 ? d.nx : axis == 1 ? d.ny : d.nz) += 1;
    return d;
}

// Index of face (i, j, k) normal to `axis` in that axis's face array.
inline std::size_t face_index(Dims cells, int axis, int i, int j, int k) {
    const Dims f = face_dims(cells, axis);
    return std::size_t(i) + std::size_t(f.nx) * (std::size_t(j) + std::size_t(f.ny) * std::size_t(k));
}

}  // namespace pyre::sim
