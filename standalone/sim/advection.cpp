#include "sim/advection.hpp"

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

void advect_scalars(const std::vector<Field3*>& fields, const MacGrid& u, float dt_s, ScalarWorkspace& ws) {
    if (fields.empty()) return;
    const Dims d = fields[0]->dims();
    const float h = fields[0]->h_m();
    const std::size_t count = fields.size();
    // Forward semi-Lagrangian step.
    std::vector<Field3>& forward = ws.forward;
    forward.resize(count);
    for (std::size_t f = 0; f < count; ++f)
        if (!(forward[f].dims() == d)) forward[f] = Field3(d, h, fields[f]->offset());
#pragma omp parallel for schedule(static) if (parallel_worth(d.count()))
    for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j)
            for (int i = 0; i < d.nx; ++i) {
                const float x = (float(i) + 0.5f) * h, y = (float(j) + 0.5f) * h, z = (float(k) + 0.5f) * h;
                const Vec3f v = u.velocity_at(x, y, z);
                const float bx = x - dt_s * v[0], by = y - dt_s * v[1], bz = z - dt_s * v[2];
                const std::size_t n = forward[0].index(i, j, k);
                for (std::size_t f = 0; f < count; ++f) forward[f][n] = fields[f]->sample(bx, by, bz);
            }
    // Backward step, error correction, limiter (into a separate buffer: neighbours
    // still read the forward values).
    std::vector<std::vector<float>>& result = ws.result;
    result.resize(count);
    for (std::vector<float>& r : result) r.resize(d.count());
#pragma omp parallel for schedule(static) if (parallel_worth(d.count()))
    for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j)
            for (int i = 0; i < d.nx; ++i) {
                const float x = (float(i) + 0.5f) * h, y = (float(j) + 0.5f) * h, z = (float(k) + 0.5f) * h;
                const Vec3f v = u.velocity_at(x, y, z);
                const float bx = x - dt_s * v[0], by = y - dt_s * v[1], bz = z - dt_s * v[2];
                const float fx = x + dt_s * v[0], fy = y + dt_s * v[1], fz = z + dt_s * v[2];
                const std::size_t n = forward[0].index(i, j, k);
                for (std::size_t f = 0; f < count; ++f) {
                    const float back = forward[f].sample(fx, fy, fz);
                    float value = forward[f][n] + 0.5f * ((*fields[f])[n] - back);
                    float lo, hi;
                    fields[f]->stencil_range(bx, by, bz, lo, hi);
                    value = std::clamp(value, lo, hi);
                    result[f][n] = value;
                }
            }
    for (std::size_t f = 0; f < count; ++f) fields[f]->data().swap(result[f]);
}

}  // namespace pyre::sim
