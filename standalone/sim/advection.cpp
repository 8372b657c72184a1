#include "sim/advection.hpp"

#include <algorithm>
#include <cmath>

namespace pyre::sim {

namespace {

// Component b (b != axis a) at the centres of the faces of axis a along one row
// (j, k): the mean of its four faces around each, which is what trilinear
// interpolation gives there, including the clamping to the box of component b's
// points along a at the domain's faces.
class TransverseRow {
public:
    TransverseRow(const Field3& ub, int a, int b, int j, int k) : along_x_(a == 0) {
        const Dims d = ub.dims();
        int q[3] = {0, j, k};
        int span = 0;  // index distance from the low to the high point along a
        if (!along_x_) {
            const int n_a = d.extent(a);
            const int lo = std::clamp(q[a] - 1, 0, n_a - 1), hi = std::min(q[a], n_a - 1);
            q[a] = lo;
            span = hi - lo;
        }
        n_x_ = d.nx;
        lo_ = ub.data().data() + ub.index(q[0], q[1], q[2]);
        hi_ = lo_ + std::size_t(span) * d.stride(a);
        sb_ = d.stride(b);
    }
    float operator()(int i) const {
        std::size_t l = std::size_t(i), h = std::size_t(i);
        if (along_x_) {  // the face's x-neighbours of component b: i - 1 and i, clamped
            l = std::size_t(std::max(i - 1, 0));
            h = std::size_t(std::min(i, n_x_ - 1));
        }
        return 0.25f * ((lo_[l] + hi_[h]) + (lo_[l + sb_] + hi_[h + sb_]));
    }

private:
    bool along_x_;
    int n_x_ = 0;
    const float* lo_ = nullptr;
    const float* hi_ = nullptr;
    std::size_t sb_ = 0;
};

}  // namespace

namespace {

// Visits every face with its own phase (0 hot, 1 fuel) and its displacement over dt in
// index units: the face's own component exact and the other two averaged onto the face,
// all of the face's own gas (ghost values across the front), so that the jump does not
// smear into either gas. visit(axis, n, i, j, k, phase, s) for face n = (i, j, k) of axis.
template <class Visit>
void for_each_face_trace(const MacGrid& u_fuel, const MacGrid& u_hot, const FacePhases& faces, float dt_s,
                         Visit&& visit) {
    const Dims cells = u_fuel.cells();
    const float steps_per_m_s = dt_s / u_fuel.dx_m();  // displacement in cells per (m/s)
    for (int axis = 0; axis < 3; ++axis) {
        const Dims fd = face_dims(cells, axis);
        const int b = (axis + 1) % 3, c = (axis + 2) % 3;
        const std::uint8_t* fuel = faces.fuel[axis].data();
#pragma omp parallel for schedule(static) if (parallel_worth(fd.count()))
        for (int k = 0; k < fd.nz; ++k)
            for (int j = 0; j < fd.ny; ++j) {
                const MacGrid* grids[2] = {&u_hot, &u_fuel};
                const TransverseRow mean_b[2] = {TransverseRow(u_hot.component(b), axis, b, j, k),
                                                 TransverseRow(u_fuel.component(b), axis, b, j, k)};
                const TransverseRow mean_c[2] = {TransverseRow(u_hot.component(c), axis, c, j, k),
                                                 TransverseRow(u_fuel.component(c), axis, c, j, k)};
                const std::size_t row = u_fuel.component(axis).index(0, j, k);
                for (int i = 0; i < fd.nx; ++i) {
                    const std::size_t n = row + std::size_t(i);
                    const int phase = fuel[n] ? 1 : 0;
                    Vec3f s;
                    s[std::size_t(axis)] = steps_per_m_s * grids[phase]->component(axis)[n];
                    s[std::size_t(b)] = steps_per_m_s * mean_b[phase](i);
                    s[std::size_t(c)] = steps_per_m_s * mean_c[phase](i);
                    visit(axis, n, i, j, k, phase, s);
                }
            }
    }
}

}  // namespace

void advect_velocity(const MacGrid& u_fuel, const MacGrid& u_hot, const FacePhases& faces, float dt_s,
                     MacGrid& out) {
    if (!(out.cells() == u_fuel.cells())) out = MacGrid(u_fuel.cells(), u_fuel.dx_m());
    const MacGrid* grids[2] = {&u_hot, &u_fuel};
    // Forward-Euler trace back from the face centre; the departure point in this
    // component's index space (face (i, j, k) is at index (i, j, k)).
    for_each_face_trace(u_fuel, u_hot, faces, dt_s, [&](int axis, std::size_t n, int i, int j, int k, int phase,
                                                        const Vec3f& s) {
        out.component(axis)[n] =
            grids[phase]->component(axis).sample_index(float(i) - s[0], float(j) - s[1], float(k) - s[2]);
    });
}

void advect_velocity_maccormack(const MacGrid& u_fuel, const MacGrid& u_hot, const FacePhases& faces,
                                const Field3& phi, float dt_s, MacGrid& forward, MacGrid& out) {
    const Dims cells = u_fuel.cells();
    advect_velocity(u_fuel, u_hot, faces, dt_s, forward);
    if (!(out.cells() == cells)) out = MacGrid(cells, u_fuel.dx_m());
    const MacGrid* grids[2] = {&u_hot, &u_fuel};
    // Faces nearer the front than the backward trace's reach (its displacement plus the
    // two stencils' cell) keep the semi-Lagrangian value: there the forward values mix
    // both gases, and the error estimate would carry the jump into either.
    const float reach_m = (float(u_fuel.max_abs() * dt_s / u_fuel.dx_m()) + 2.0f) * u_fuel.dx_m();
    for_each_face_trace(u_fuel, u_hot, faces, dt_s, [&](int axis, std::size_t n, int i, int j, int k, int phase,
                                                        const Vec3f& s) {
        const Field3& own = grids[phase]->component(axis);
        const Field3& ahead = forward.component(axis);
        int lo_cell[3] = {i, j, k};
        lo_cell[axis] -= 1;  // face i of axis a lies between cells i - 1 and i along a
        const int hi_cell[3] = {std::min(i, cells.nx - 1), std::min(j, cells.ny - 1), std::min(k, cells.nz - 1)};
        const float near_m = std::min(std::fabs(phi(std::max(lo_cell[0], 0), std::max(lo_cell[1], 0), std::max(lo_cell[2], 0))),
                                      std::fabs(phi(hi_cell[0], hi_cell[1], hi_cell[2])));
        const float reach_cells = reach_m / u_fuel.dx_m();
        const float edge_cells = float(std::min({i, j, k, cells.nx - i, cells.ny - j, cells.nz - k}));
        if (near_m < reach_m || edge_cells < reach_cells + 1.0f) {
            out.component(axis)[n] = ahead[n];
            return;
        }
        // Selle et al. 2008: the forward result traced forward again estimates the
        // step's error, half of which is taken back, clamped to the 8 points the
        // forward step interpolated.
        const Field3::Stencil from = own.stencil(float(i) - s[0], float(j) - s[1], float(k) - s[2]);
        const float back = ahead.sample_index(float(i) + s[0], float(j) + s[1], float(k) + s[2]);
        float lo, hi;
        own.range(from, lo, hi);
        out.component(axis)[n] = std::clamp(ahead[n] + 0.5f * (own[n] - back), lo, hi);
    });
}

namespace {

// 1D max filter of half-width R along `axis` of a per-cell mask.
void dilate_axis(const std::vector<std::uint8_t>& src, std::vector<std::uint8_t>& dst, Dims c, int axis, int R) {
    const AxisView v = view_along(c, axis);
    dst.resize(src.size());
    if (v.inner == 1) {  // along x: a sliding count of the set cells in [i - R, i + R]
        const int n = v.along;
#pragma omp parallel for schedule(static) if (parallel_worth(c.count()))
        for (long row = 0; row < long(v.outer); ++row) {
            const std::uint8_t* in = src.data() + std::size_t(row) * std::size_t(n);
            std::uint8_t* out = dst.data() + std::size_t(row) * std::size_t(n);
            int count = 0;
            for (int t = 0; t <= std::min(R, n - 1); ++t) count += in[t] != 0;
            for (int i = 0; i < n; ++i) {
                out[i] = count > 0;
                if (i + R + 1 < n) count += in[i + R + 1] != 0;
                if (i - R >= 0) count -= in[i - R] != 0;
            }
        }
        return;
    }
    const long lines = long(v.outer) * v.along;
#pragma omp parallel for schedule(static) if (parallel_worth(c.count()))
    for (long line = 0; line < lines; ++line) {
        const std::size_t o = std::size_t(line / v.along);
        const int at = int(line % v.along);
        std::uint8_t* out = dst.data() + std::size_t(line) * v.inner;
        const std::uint8_t* first = src.data() + (o * std::size_t(v.along) + std::size_t(std::max(0, at - R))) * v.inner;
        const int taps = std::min(v.along - 1, at + R) - std::max(0, at - R) + 1;
        for (std::size_t n = 0; n < v.inner; ++n) {
            std::uint8_t m = 0;
            for (int t = 0; t < taps; ++t) m |= first[std::size_t(t) * v.inner + n];
            out[n] = m != 0;
        }
    }
}

}  // namespace

void advect_scalars(const std::vector<Field3*>& fields, const std::vector<float>& ambient, const MacGrid& u,
                    float dt_s, ScalarWorkspace& ws) {
    if (fields.empty()) return;
    const Dims d = fields[0]->dims();
    const float h = fields[0]->h_m();
    const float steps_per_m_s = dt_s / h;  // displacement in scalar cells per (m/s)
    const std::size_t count = fields.size(), size = d.count();
    // Which velocity cells can change: any non-ambient scalar within reach.
    const Dims c = u.cells();
    const int r = d.nx / c.nx;
    ws.active.assign(c.count(), 0);
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (int K = 0; K < c.nz; ++K)
        for (int J = 0; J < c.ny; ++J)
            for (int I = 0; I < c.nx; ++I) {
                bool any = false;
                for (int k = K * r; k < (K + 1) * r && !any; ++k)
                    for (int j = J * r; j < (J + 1) * r && !any; ++j)
                        for (int i = I * r; i < (I + 1) * r && !any; ++i) {
                            const std::size_t n = fields[0]->index(i, j, k);
                            for (std::size_t f = 0; f < count && !any; ++f) any = (*fields[f])[n] != ambient[f];
                        }
                ws.active[std::size_t(I) + std::size_t(c.nx) * (std::size_t(J) + std::size_t(c.ny) * std::size_t(K))] = any;
            }
    const int R = int(std::ceil(double(u.max_abs()) * double(dt_s) / double(u.dx_m()))) + 1;
    dilate_axis(ws.active, ws.dilated, c, 0, R);
    dilate_axis(ws.dilated, ws.active, c, 1, R);
    dilate_axis(ws.active, ws.dilated, c, 2, R);
    const std::vector<std::uint8_t>& live = ws.dilated;
    auto live_at = [&](int i, int j, int k) {
        return live[std::size_t(i / r) + std::size_t(c.nx) * (std::size_t(j / r) + std::size_t(c.ny) * std::size_t(k / r))] != 0;
    };
    std::vector<Field3>& forward = ws.forward;
    forward.resize(count);
    ws.result.resize(count);
    for (std::vector<float>& a : ws.result) a.resize(size);
    for (std::size_t f = 0; f < count; ++f)
        if (!(forward[f].dims() == d)) forward[f] = Field3(d, h, fields[f]->offset());
    // u at a scalar cell's centre: the mean of the velocity cell's faces when the grids
    // coincide (what trilinear interpolation gives there), in scalar cells per step.
    const auto displacement = [&](int i, int j, int k) {
        Vec3f v;
        if (r == 1) {
            v = u.cell_centred(i, j, k);
        } else {
            const float x = (float(i) + 0.5f) * h, y = (float(j) + 0.5f) * h, z = (float(k) + 0.5f) * h;
            v = u.velocity_at(x, y, z);
        }
        for (float& component : v) component *= steps_per_m_s;
        return v;
    };
    // Forward semi-Lagrangian step (departure point in cells: cell (i, j, k) is at
    // index (i, j, k)).
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j)
            for (int i = 0; i < d.nx; ++i) {
                const std::size_t n = forward[0].index(i, j, k);
                if (!live_at(i, j, k)) {
                    for (std::size_t f = 0; f < count; ++f) forward[f][n] = (*fields[f])[n];
                    continue;
                }
                const Vec3f s = displacement(i, j, k);
                const Field3::Stencil from = fields[0]->stencil(float(i) - s[0], float(j) - s[1], float(k) - s[2]);
                for (std::size_t f = 0; f < count; ++f) forward[f][n] = fields[f]->interpolate(from);
            }
    // Backward step, error correction, and the limiter's bounds from the 8 points the
    // forward step interpolated (into a separate buffer: neighbours still read the
    // forward values).
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j)
            for (int i = 0; i < d.nx; ++i) {
                const std::size_t n = forward[0].index(i, j, k);
                if (!live_at(i, j, k)) {
                    for (std::size_t f = 0; f < count; ++f) ws.result[f][n] = (*fields[f])[n];
                    continue;
                }
                const Vec3f s = displacement(i, j, k);
                const Field3::Stencil from = fields[0]->stencil(float(i) - s[0], float(j) - s[1], float(k) - s[2]);
                const Field3::Stencil to = fields[0]->stencil(float(i) + s[0], float(j) + s[1], float(k) + s[2]);
                for (std::size_t f = 0; f < count; ++f) {
                    float lo, hi;
                    fields[f]->range(from, lo, hi);
                    const float back = forward[f].interpolate(to);
                    const float value = forward[f][n] + 0.5f * ((*fields[f])[n] - back);
                    ws.result[f][n] = std::clamp(value, lo, hi);
                }
            }
    for (std::size_t f = 0; f < count; ++f) fields[f]->data().swap(ws.result[f]);
}

}  // namespace pyre::sim
