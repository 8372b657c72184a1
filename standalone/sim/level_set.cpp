#include "sim/level_set.hpp"


#include <cmath>
#include <limits>

namespace pyre::sim {

void advect_level_set(const Field3& phi, const std::array<Field3, 3>& n, const MacGrid& u_fuel, float S_m_per_s,
                      float dt_s, Field3& phi_out) {
    const Dims d = phi.dims();
    const float h = phi.h_m();
    const float steps_per_m_s = dt_s / h;  // displacement in cells per (m/s)
    if (!(phi_out.dims() == d)) phi_out = Field3(d, h, phi.offset());
#pragma omp parallel for schedule(static) if (parallel_worth(d.count()))
    for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j)
            for (int i = 0; i < d.nx; ++i) {
                const std::size_t c = phi.index(i, j, k);
                const Vec3f u = u_fuel.cell_centred(i, j, k);
                const float wx = u[0] + S_m_per_s * n[0][c], wy = u[1] + S_m_per_s * n[1][c],
                            wz = u[2] + S_m_per_s * n[2][c];
                // The departure point in cells (cell (i, j, k) is at index (i, j, k)).
                phi_out[c] = phi.sample_index(float(i) - steps_per_m_s * wx, float(j) - steps_per_m_s * wy,
                                              float(k) - steps_per_m_s * wz);
            }
}

namespace {

// Godunov update of |grad d| = 1 from the smallest neighbour per axis.
inline float eikonal(float a, float b, float c, float h) {
    // sort a <= b <= c
    if (a > b) std::swap(a, b);
    if (b > c) std::swap(b, c);
    if (a > b) std::swap(a, b);
    float d = a + h;
    if (d <= b) return d;
    d = 0.5f * (a + b + std::sqrt(std::max(0.0f, 2.0f * h * h - (a - b) * (a - b))));
    if (d <= c) return d;
    const float s = a + b + c;
    const float q = a * a + b * b + c * c - h * h;
    return (s + std::sqrt(std::max(0.0f, s * s - 3.0f * q))) / 3.0f;
}

}  // namespace

void reinitialise(Field3& phi, float band_m) {
    ReinitialiseWorkspace workspace;
    reinitialise(phi, band_m, workspace);
}

void reinitialise(Field3& phi, float band_m, ReinitialiseWorkspace& ws) {
    const Dims n = phi.dims();
    const float h = phi.h_m();
    const float big = std::numeric_limits<float>::max();
    std::vector<float>& dist = ws.dist;
    std::vector<std::uint8_t>& frozen = ws.frozen;
    dist.resize(n.count());
    frozen.resize(n.count());
    int lo[3] = {n.nx, n.ny, n.nz}, hi[3] = {-1, -1, -1};

    // Cells next to the front (a neighbour of the other sign): d = |phi| / |grad phi|
    // with central differences, the distance to the linearised front (Chopp 2001).
#pragma omp parallel for schedule(static) if (parallel_worth(n.count()))
    for (int k = 0; k < n.nz; ++k)
        for (int j = 0; j < n.ny; ++j)
            for (int i = 0; i < n.nx; ++i) {
                const std::size_t c = phi.index(i, j, k);
                const float p = phi[c];
                bool crossing = false;
                float axis_distance = big;  // fallback: nearest crossing along an axis
                for (int axis = 0; axis < 3; ++axis)
                    for (int side = -1; side <= 1; side += 2) {
                        int q[3] = {i, j, k};
                        q[axis] += side;
                        const int ext = axis == 0 ? n.nx : axis == 1 ? n.ny : n.nz;
                        if (q[axis] < 0 || q[axis] >= ext) continue;
                        const float pn = phi(q[0], q[1], q[2]);
                        if ((p > 0.0f) == (pn > 0.0f)) continue;
                        crossing = true;
                        axis_distance = std::min(axis_distance, h * std::fabs(p) / std::max(std::fabs(p - pn), 1e-30f));
                    }
                dist[c] = big;
                frozen[c] = 0;
                if (!crossing) continue;
                const float gx = phi.centred_derivative(i, j, k, 0), gy = phi.centred_derivative(i, j, k, 1),
                            gz = phi.centred_derivative(i, j, k, 2);
                const float g = std::sqrt(gx * gx + gy * gy + gz * gz);
                float d = g > 1e-6f ? std::fabs(p) / g : axis_distance;
                dist[c] = std::min(d, axis_distance);
                frozen[c] = 1;
            }
    for (int k = 0; k < n.nz; ++k)
        for (int j = 0; j < n.ny; ++j)
            for (int i = 0; i < n.nx; ++i)
                if (frozen[phi.index(i, j, k)]) {
                    lo[0] = std::min(lo[0], i); hi[0] = std::max(hi[0], i);
                    lo[1] = std::min(lo[1], j); hi[1] = std::max(hi[1], j);
                    lo[2] = std::min(lo[2], k); hi[2] = std::max(hi[2], k);
                }
    if (hi[0] < 0) {  // no front: clamp only
        for (float& p : phi.data()) p = p > 0.0f ? band_m : -band_m;
        return;
    }
    const int pad = int(std::ceil(band_m / h)) + 1;
    const int ext[3] = {n.nx, n.ny, n.nz};
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::max(0, lo[a] - pad);
        hi[a] = std::min(ext[a] - 1, hi[a] + pad);
    }
    // Eight Gauss-Seidel sweeps over the box (sequential: the sweep order matters).
    for (int sweep = 0; sweep < 8; ++sweep) {
        const int di = (sweep & 1) ? -1 : 1, dj = (sweep & 2) ? -1 : 1, dk = (sweep & 4) ? -1 : 1;
        for (int k = dk > 0 ? lo[2] : hi[2]; k >= lo[2] && k <= hi[2]; k += dk)
            for (int j = dj > 0 ? lo[1] : hi[1]; j >= lo[1] && j <= hi[1]; j += dj)
                for (int i = di > 0 ? lo[0] : hi[0]; i >= lo[0] && i <= hi[0]; i += di) {
                    const std::size_t c = phi.index(i, j, k);
                    if (frozen[c]) continue;
                    auto nb = [&](int axis) {
                        float m = big;
                        int q[3] = {i, j, k};
                        if (q[axis] > 0) { q[axis] -= 1; m = std::min(m, dist[phi.index(q[0], q[1], q[2])]); q[axis] += 1; }
                        if (q[axis] < ext[axis] - 1) { q[axis] += 1; m = std::min(m, dist[phi.index(q[0], q[1], q[2])]); }
                        return m;
                    };
                    const float a = nb(0), b = nb(1), cc = nb(2);
                    if (std::min({a, b, cc}) >= band_m + h) continue;
                    const float d = eikonal(std::min(a, band_m + h), std::min(b, band_m + h), std::min(cc, band_m + h), h);
                    dist[c] = std::min(dist[c], d);
                }
    }
#pragma omp parallel for schedule(static) if (parallel_worth(n.count()))
    for (int k = 0; k < n.nz; ++k)
        for (int j = 0; j < n.ny; ++j)
            for (int i = 0; i < n.nx; ++i) {
                const std::size_t c = phi.index(i, j, k);
                const float d = std::min(dist[c], band_m);
                phi[c] = phi[c] > 0.0f ? d : -d;
            }
}

}  // namespace pyre::sim
