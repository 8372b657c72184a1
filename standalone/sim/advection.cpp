#include "sim/advection.hpp"

#include <cmath>

namespace pyre::sim {

void advect_velocity(const MacGrid& u_fuel, const MacGrid& u_hot, const FacePhases& faces, float dt_s,
                     MacGrid& out) {
    const Dims cells = u_fuel.cells();
    if (!(out.cells() == cells)) out = MacGrid(cells, u_fuel.dx_m());
    const float h = u_fuel.dx_m();
    for (int axis = 0; axis < 3; ++axis) {
        const Dims fd = face_dims(cells, axis);
        const Vec3f offset = u_fuel.component(axis).offset();
        Field3& dst = out.component(axis);
        const std::uint8_t* fuel = faces.fuel[axis].data();
#pragma omp parallel for schedule(static) if (parallel_worth(fd.count()))
        for (int k = 0; k < fd.nz; ++k)
            for (int j = 0; j < fd.ny; ++j)
                for (int i = 0; i < fd.nx; ++i) {
                    const std::size_t n = dst.index(i, j, k);
                    const MacGrid& src = fuel[n] ? u_fuel : u_hot;
                    const float x = (float(i) + offset[0]) * h, y = (float(j) + offset[1]) * h,
                                z = (float(k) + offset[2]) * h;
                    // Forward-Euler trace back with the face's own component exact.
                    Vec3f v0 = src.velocity_at(x, y, z);
                    v0[std::size_t(axis)] = src.component(axis)[n];
                    dst[n] = src.component(axis).sample(x - dt_s * v0[0], y - dt_s * v0[1], z - dt_s * v0[2]);
                }
    }
}

namespace {

// 1D max filter of half-width R along `axis` of a per-cell mask.
void dilate_axis(const std::vector<std::uint8_t>& src, std::vector<std::uint8_t>& dst, Dims c, int axis, int R) {
    const int ext = axis == 0 ? c.nx : axis == 1 ? c.ny : c.nz;
    const std::size_t stride = axis == 0 ? 1 : axis == 1 ? std::size_t(c.nx) : std::size_t(c.nx) * std::size_t(c.ny);
    dst.resize(src.size());
#pragma omp parallel for schedule(static) if (parallel_worth(c.count()))
    for (int k = 0; k < c.nz; ++k)
        for (int j = 0; j < c.ny; ++j)
            for (int i = 0; i < c.nx; ++i) {
                int q[3] = {i, j, k};
                const int at = q[axis];
                q[axis] = 0;
                const std::size_t base = std::size_t(q[0]) + std::size_t(c.nx) * (std::size_t(q[1]) + std::size_t(c.ny) * std::size_t(q[2]));
                std::uint8_t m = 0;
                for (int t = std::max(0, at - R); t <= std::min(ext - 1, at + R) && !m; ++t) m = src[base + std::size_t(t) * stride];
                dst[base + std::size_t(at) * stride] = m;
            }
}

}  // namespace

void advect_scalars(const std::vector<Field3*>& fields, const std::vector<float>& ambient, const MacGrid& u,
                    float dt_s, ScalarWorkspace& ws) {
    if (fields.empty()) return;
    const Dims d = fields[0]->dims();
    const float h = fields[0]->h_m();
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
    for (auto* v : {&ws.result, &ws.lo, &ws.hi}) {
        v->resize(count);
        for (std::vector<float>& a : *v) a.resize(size);
    }
    for (std::vector<float>& a : ws.velocity) a.resize(size);
    for (std::size_t f = 0; f < count; ++f)
        if (!(forward[f].dims() == d)) forward[f] = Field3(d, h, fields[f]->offset());
    // Forward semi-Lagrangian step; the limiter's bounds come from the same 8 points.
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j)
            for (int i = 0; i < d.nx; ++i) {
                const std::size_t n = forward[0].index(i, j, k);
                if (!live_at(i, j, k)) {
                    for (std::size_t f = 0; f < count; ++f) forward[f][n] = (*fields[f])[n];
                    continue;
                }
                const float x = (float(i) + 0.5f) * h, y = (float(j) + 0.5f) * h, z = (float(k) + 0.5f) * h;
                const Vec3f v = u.velocity_at(x, y, z);
                const float bx = x - dt_s * v[0], by = y - dt_s * v[1], bz = z - dt_s * v[2];
                for (int a = 0; a < 3; ++a) ws.velocity[std::size_t(a)][n] = v[std::size_t(a)];
                for (std::size_t f = 0; f < count; ++f)
                    forward[f][n] = fields[f]->sample_with_range(bx, by, bz, ws.lo[f][n], ws.hi[f][n]);
            }
    // Backward step, error correction, limiter (into a separate buffer: neighbours
    // still read the forward values).
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j)
            for (int i = 0; i < d.nx; ++i) {
                const std::size_t n = forward[0].index(i, j, k);
                if (!live_at(i, j, k)) {
                    for (std::size_t f = 0; f < count; ++f) ws.result[f][n] = (*fields[f])[n];
                    continue;
                }
                const float x = (float(i) + 0.5f) * h, y = (float(j) + 0.5f) * h, z = (float(k) + 0.5f) * h;
                const float fx = x + dt_s * ws.velocity[0][n], fy = y + dt_s * ws.velocity[1][n],
                            fz = z + dt_s * ws.velocity[2][n];
                for (std::size_t f = 0; f < count; ++f) {
                    const float back = forward[f].sample(fx, fy, fz);
                    const float value = forward[f][n] + 0.5f * ((*fields[f])[n] - back);
                    ws.result[f][n] = std::clamp(value, ws.lo[f][n], ws.hi[f][n]);
                }
            }
    for (std::size_t f = 0; f < count; ++f) fields[f]->data().swap(ws.result[f]);
}

}  // namespace pyre::sim
