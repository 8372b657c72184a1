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

    // Trilinear sample at a position in metres from the domain origin, clamped to
    // the box of sample points.
    float sample(float x_m, float y_m, float z_m) const {
        const float inv_h = 1.0f / h_m_;
        return sample_index(x_m * inv_h - offset_[0], y_m * inv_h - offset_[1], z_m * inv_h - offset_[2]);
    }
    // Trilinear sample in index coordinates (gx = i is the point of index i).
    float sample_index(float gx, float gy, float gz) const {
        int i0, j0, k0;
        float fx, fy, fz;
        locate(gx, dims_.nx, i0, fx);
        locate(gy, dims_.ny, j0, fy);
        locate(gz, dims_.nz, k0, fz);
        const int di = dims_.nx > 1 ? 1 : 0;
        const std::size_t sj = dims_.ny > 1 ? std::size_t(dims_.nx) : 0;
        const std::size_t sk = dims_.nz > 1 ? std::size_t(dims_.nx) * std::size_t(dims_.ny) : 0;
        const std::size_t n = index(i0, j0, k0);
        const float* p = data_.data();
        const float c00 = p[n] + fx * (p[n + di] - p[n]);
        const float c10 = p[n + sj] + fx * (p[n + sj + di] - p[n + sj]);
        const float c01 = p[n + sk] + fx * (p[n + sk + di] - p[n + sk]);
        const float c11 = p[n + sj + sk] + fx * (p[n + sj + sk + di] - p[n + sj + sk]);
        const float c0 = c00 + fy * (c10 - c00);
        const float c1 = c01 + fy * (c11 - c01);
        return c0 + fz * (c1 - c0);
    }
    // Trilinear sample (metres) and the min and max of its 8 points in one pass.
    float sample_with_range(float x_m, float y_m, float z_m, float& lo, float& hi) const {
        const float inv_h = 1.0f / h_m_;
        return sample_index_with_range(x_m * inv_h - offset_[0], y_m * inv_h - offset_[1], z_m * inv_h - offset_[2],
                                       lo, hi);
    }
    // The min and max of the 8 points sample_index(gx, gy, gz) interpolates between.
    void range_index(float gx, float gy, float gz, float& lo, float& hi) const {
        int i0, j0, k0;
        float fx, fy, fz;
        locate(gx, dims_.nx, i0, fx);
        locate(gy, dims_.ny, j0, fy);
        locate(gz, dims_.nz, k0, fz);
        const int di = dims_.nx > 1 ? 1 : 0;
        const std::size_t sj = dims_.ny > 1 ? std::size_t(dims_.nx) : 0;
        const std::size_t sk = dims_.nz > 1 ? std::size_t(dims_.nx) * std::size_t(dims_.ny) : 0;
        const std::size_t n = index(i0, j0, k0);
        const float* p = data_.data();
        lo = std::min({p[n], p[n + di], p[n + sj], p[n + sj + di], p[n + sk], p[n + sk + di], p[n + sj + sk],
                       p[n + sj + sk + di]});
        hi = std::max({p[n], p[n + di], p[n + sj], p[n + sj + di], p[n + sk], p[n + sk + di], p[n + sj + sk],
                       p[n + sj + sk + di]});
    }
    // The same in index coordinates.
    float sample_index_with_range(float gx, float gy, float gz, float& lo, float& hi) const {
        int i0, j0, k0;
        float fx, fy, fz;
        locate(gx, dims_.nx, i0, fx);
        locate(gy, dims_.ny, j0, fy);
        locate(gz, dims_.nz, k0, fz);
        const int di = dims_.nx > 1 ? 1 : 0;
        const std::size_t sj = dims_.ny > 1 ? std::size_t(dims_.nx) : 0;
        const std::size_t sk = dims_.nz > 1 ? std::size_t(dims_.nx) * std::size_t(dims_.ny) : 0;
        const std::size_t n = index(i0, j0, k0);
        const float* p = data_.data();
        const float v000 = p[n], v100 = p[n + di], v010 = p[n + sj], v110 = p[n + sj + di];
        const float v001 = p[n + sk], v101 = p[n + sk + di], v011 = p[n + sj + sk], v111 = p[n + sj + sk + di];
        lo = std::min({v000, v100, v010, v110, v001, v101, v011, v111});
        hi = std::max({v000, v100, v010, v110, v001, v101, v011, v111});
        const float c00 = v000 + fx * (v100 - v000), c10 = v010 + fx * (v110 - v010);
        const float c01 = v001 + fx * (v101 - v001), c11 = v011 + fx * (v111 - v011);
        const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
        return c0 + fz * (c1 - c0);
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

}  // namespace pyre::sim
