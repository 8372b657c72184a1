#include "sim/mixing.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace pyre::sim {
namespace {

// The half-open box [lo, hi) of the cells whose value is not `ambient`; empty (lo = hi)
// when there are none.
struct CellBox {
    std::array<int, 3> lo{0, 0, 0}, hi{0, 0, 0};
    bool empty() const { return lo[0] >= hi[0] || lo[1] >= hi[1] || lo[2] >= hi[2]; }
};

CellBox differing_box(const Field3& f, float ambient) {
    const Dims d = f.dims();
    CellBox box;
    box.lo = {d.nx, d.ny, d.nz};
    box.hi = {0, 0, 0};
    for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j) {
            const float* row = f.data().data() + f.index(0, j, k);
            int first = -1, last = -1;
            for (int i = 0; i < d.nx; ++i)
                if (row[i] != ambient) {
                    if (first < 0) first = i;
                    last = i;
                }
            if (first < 0) continue;
            box.lo = {std::min(box.lo[0], first), std::min(box.lo[1], j), std::min(box.lo[2], k)};
            box.hi = {std::max(box.hi[0], last + 1), std::max(box.hi[1], j + 1), std::max(box.hi[2], k + 1)};
        }
    return box;
}

}  // namespace

void mix_scalars(const std::vector<MixedScalar>& scalars, float kappa_m2_per_s, float dt_s, MixingWorkspace& ws) {
    if (!(kappa_m2_per_s > 0.0f) || scalars.empty()) return;
    const float h = scalars.front().field->h_m();
    const float lambda_total = kappa_m2_per_s * dt_s / (h * h);
    const int passes = std::max(1, int(std::ceil(lambda_total * 6.0f)));
    const float lambda = lambda_total / float(passes);
    for (const MixedScalar& scalar : scalars) {
        Field3& q = *scalar.field;
        const float ambient = scalar.ambient, negligible = scalar.negligible;
        const Dims d = q.dims();
        CellBox box = differing_box(q, ambient);
        if (box.empty()) continue;
        for (int pass = 0; pass < passes; ++pass) {
            // The cells this pass can change: the differing ones and their neighbours.
            for (int a = 0; a < 3; ++a) {
                box.lo[a] = std::max(0, box.lo[a] - 1);
                box.hi[a] = std::min(d.extent(a), box.hi[a] + 1);
            }
            // The box and a one-cell halo, copied: the halo holds the neighbours' values,
            // or the cell's own beyond the domain's faces (no flux through them).
            const int px = box.hi[0] - box.lo[0] + 2, py = box.hi[1] - box.lo[1] + 2, pz = box.hi[2] - box.lo[2] + 2;
            const std::size_t psj = std::size_t(px), psk = std::size_t(px) * std::size_t(py);
            ws.padded.resize(psk * std::size_t(pz));
            float* padded = ws.padded.data();
#pragma omp parallel for schedule(static) if (parallel_worth(psk * std::size_t(pz)))
            for (int c = 0; c < pz; ++c)
                for (int b = 0; b < py; ++b) {
                    const int k = std::clamp(box.lo[2] + c - 1, 0, d.nz - 1);
                    const int j = std::clamp(box.lo[1] + b - 1, 0, d.ny - 1);
                    const float* src = q.data().data() + q.index(0, j, k);
                    float* dst = padded + std::size_t(b) * psj + std::size_t(c) * psk;
                    for (int a = 0; a < px; ++a) dst[a] = src[std::clamp(box.lo[0] + a - 1, 0, d.nx - 1)];
                }
#pragma omp parallel for schedule(static) if (parallel_worth(psk * std::size_t(pz)))
            for (int c = 1; c < pz - 1; ++c)
                for (int b = 1; b < py - 1; ++b) {
                    const float* p = padded + std::size_t(b) * psj + std::size_t(c) * psk;
                    const float* below = p - psj;  // the rows around this one
                    const float* above = p + psj;
                    const float* behind = p - psk;
                    const float* ahead = p + psk;
                    float* out = q.data().data() + q.index(box.lo[0], box.lo[1] + b - 1, box.lo[2] + c - 1);
                    for (int a = 1; a < px - 1; ++a) {
                        const float sum = p[a - 1] + p[a + 1] + below[a] + above[a] + behind[a] + ahead[a];
                        const float mixed = p[a] + lambda * (sum - 6.0f * p[a]);
                        out[a - 1] = std::fabs(mixed - ambient) < negligible ? ambient : mixed;
                    }
                }
        }
    }
}

}  // namespace pyre::sim
