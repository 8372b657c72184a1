#include "sim/pressure_solver.hpp"

#include <omp.h>

#include <cmath>

namespace pyre::sim {

namespace {

constexpr int kSmoothingSweeps = 2;   // red-black Gauss-Seidel sweeps before and after
constexpr int kCoarsestSweeps = 24;   // symmetric sweeps on the coarsest level
constexpr int kCoarsestMaxDim = 4;    // stop coarsening at this size

std::size_t face_index(Dims n, int axis, int i, int j, int k) {
    const Dims f = face_dims(n, axis);
    return std::size_t(i) + std::size_t(f.nx) * (std::size_t(j) + std::size_t(f.ny) * std::size_t(k));
}

// sum over faces of beta * x_neighbour (neighbours outside the box are p = 0).
template <typename T>
inline T neighbour_sum(const std::array<std::vector<float>, 3>& beta, Dims n, const T* x, int i, int j, int k,
                       std::size_t c) {
    const std::size_t sx = 1, sy = std::size_t(n.nx), sz = std::size_t(n.nx) * std::size_t(n.ny);
    const std::size_t fx = std::size_t(i) + std::size_t(n.nx + 1) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k));
    const std::size_t fy = std::size_t(i) + std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny + 1) * std::size_t(k));
    const std::size_t fz = c;  // z-faces share the cell layout for k < nz
    T s = 0;
    if (i > 0) s += T(beta[0][fx]) * x[c - sx];
    if (i < n.nx - 1) s += T(beta[0][fx + 1]) * x[c + sx];
    if (j > 0) s += T(beta[1][fy]) * x[c - sy];
    if (j < n.ny - 1) s += T(beta[1][fy + std::size_t(n.nx)]) * x[c + sy];
    if (k > 0) s += T(beta[2][fz]) * x[c - sz];
    if (k < n.nz - 1) s += T(beta[2][fz + sz]) * x[c + sz];
    return s;
}

// Trilinear prolongation weight, per axis, of coarse point I for fine point i
// (cell centred; constant extrapolation where the second coarse point is outside).
inline float weight(int i, int I, int n_coarse) {
    const int parent = i >> 1;
    const int other = (i & 1) ? parent + 1 : parent - 1;
    const bool other_inside = other >= 0 && other < n_coarse;
    if (I == parent) return other_inside ? 0.75f : 1.0f;
    if (I == other) return 0.25f;
    return 0.0f;
}

}  // namespace

template <typename T>
double dot(const std::vector<T>& a, const std::vector<T>& b) {
    const int threads = parallel_worth(a.size()) ? omp_get_max_threads() : 1;
    std::vector<double> partial(std::size_t(threads) * 8, 0.0);
    const std::size_t size = a.size();
#pragma omp parallel num_threads(threads)
    {
        const int t = omp_get_thread_num();
        const int nt = omp_get_num_threads();
        const std::size_t begin = size * std::size_t(t) / std::size_t(nt);
        const std::size_t end = size * std::size_t(t + 1) / std::size_t(nt);
        double s = 0.0;
        for (std::size_t n = begin; n < end; ++n) s += double(a[n]) * double(b[n]);
        partial[std::size_t(t) * 8] = s;
    }
    double sum = 0.0;
    for (int t = 0; t < threads; ++t) sum += partial[std::size_t(t) * 8];
    return sum;
}
template double dot(const std::vector<float>&, const std::vector<float>&);
template double dot(const std::vector<double>&, const std::vector<double>&);

void PressureSolver::set_operator(Dims cells, float h_m, const std::array<std::vector<float>, 3>& beta) {
    // The hierarchy's sizes; existing levels' storage is reused (no allocation when
    // the grid does not change between steps).
    std::vector<Dims> sizes{cells};
    while (std::min({sizes.back().nx, sizes.back().ny, sizes.back().nz}) > kCoarsestMaxDim) {
        const Dims f = sizes.back();
        sizes.push_back(Dims{(f.nx + 1) / 2, (f.ny + 1) / 2, (f.nz + 1) / 2});
    }
    levels_.resize(sizes.size());
    for (std::size_t l = 0; l < sizes.size(); ++l) {
        levels_[l].n = sizes[l];
        levels_[l].h_m = h_m * float(1 << l);
    }
    for (int axis = 0; axis < 3; ++axis) levels_[0].beta[axis] = beta[axis];
    for (std::size_t l = 1; l < levels_.size(); ++l) {
        const Level& F = levels_[l - 1];
        Level& coarse = levels_[l];
        const Dims f = F.n;
        for (int axis = 0; axis < 3; ++axis) {
            const Dims cd = face_dims(coarse.n, axis);
            const int fine_extent = axis == 0 ? f.nx : axis == 1 ? f.ny : f.nz;
            coarse.beta[axis].resize(cd.count());  // every face written below
#pragma omp parallel for schedule(static) if (parallel_worth(cd.count()))
            for (int K = 0; K < cd.nz; ++K)
                for (int J = 0; J < cd.ny; ++J)
                    for (int I = 0; I < cd.nx; ++I) {
                        // The coarse face's plane on the fine grid, and its 2x2 fine faces.
                        int c[3] = {I, J, K};
                        float sum = 0.0f;
                        for (int b = 0; b < 2; ++b)
                            for (int a = 0; a < 2; ++a) {
                                int fi[3];
                                int t = 0;
                                for (int d = 0; d < 3; ++d) {
                                    if (d == axis) {
                                        fi[d] = std::min(2 * c[d], fine_extent);
                                    } else {
                                        fi[d] = 2 * c[d] + (t++ == 0 ? a : b);
                                    }
                                }
                                const int ext[3] = {f.nx, f.ny, f.nz};
                                bool inside = true;
                                for (int d = 0; d < 3; ++d)
                                    if (d != axis && fi[d] >= ext[d]) inside = false;
                                if (inside) sum += F.beta[axis][face_index(f, axis, fi[0], fi[1], fi[2])];
                            }
                        coarse.beta[axis][face_index(coarse.n, axis, I, J, K)] = 0.25f * sum;
                    }
        }
    }
    for (Level& L : levels_) {
        const Dims n = L.n;
        L.diag.resize(n.count());
#pragma omp parallel for schedule(static) if (parallel_worth(n.count()))
        for (int k = 0; k < n.nz; ++k)
            for (int j = 0; j < n.ny; ++j)
                for (int i = 0; i < n.nx; ++i) {
                    const float d = L.beta[0][face_index(n, 0, i, j, k)] + L.beta[0][face_index(n, 0, i + 1, j, k)] +
                                    L.beta[1][face_index(n, 1, i, j, k)] + L.beta[1][face_index(n, 1, i, j + 1, k)] +
                                    L.beta[2][face_index(n, 2, i, j, k)] + L.beta[2][face_index(n, 2, i, j, k + 1)];
                    L.diag[std::size_t(i) + std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k))] = d;
                }
        L.x.resize(n.count());  // every entry is written before it is read
        L.b.resize(n.count());
        L.r.resize(n.count());
    }
}

template <typename T>
void PressureSolver::apply_level(const Level& L, const std::vector<T>& x, std::vector<T>& y) const {
    const Dims n = L.n;
    const T inv_h2 = T(1) / (T(L.h_m) * T(L.h_m));
    y.resize(n.count());
#pragma omp parallel for schedule(static) if (parallel_worth(n.count()))
    for (int k = 0; k < n.nz; ++k)
        for (int j = 0; j < n.ny; ++j) {
            std::size_t c = std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k));
            for (int i = 0; i < n.nx; ++i, ++c) {
                const float d = L.diag[c];
                y[c] = d > 0.0f ? (T(d) * x[c] - neighbour_sum(L.beta, n, x.data(), i, j, k, c)) * inv_h2 : T(0);
            }
        }
}

void PressureSolver::apply(const std::vector<float>& x, std::vector<float>& y) const { apply_level(levels_[0], x, y); }
void PressureSolver::apply(const std::vector<double>& x, std::vector<double>& y) const { apply_level(levels_[0], x, y); }

void PressureSolver::residual(const Level& L, const std::vector<float>& x, const std::vector<float>& b,
                              std::vector<float>& r) const {
    apply_level(L, x, r);
    const std::size_t size = r.size();
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (std::size_t c = 0; c < size; ++c) r[c] = L.diag[c] > 0.0f ? b[c] - r[c] : 0.0f;
}

void PressureSolver::smooth(Level& L, int colour) const {
    const Dims n = L.n;
    const float h2 = L.h_m * L.h_m;
#pragma omp parallel for schedule(static) if (parallel_worth(n.count()))
    for (int k = 0; k < n.nz; ++k)
        for (int j = 0; j < n.ny; ++j) {
            const int i0 = (j + k + colour) & 1;
            const std::size_t row = std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k));
            for (int i = i0; i < n.nx; i += 2) {
                const std::size_t c = row + std::size_t(i);
                const float d = L.diag[c];
                if (d > 0.0f) L.x[c] = (h2 * L.b[c] + neighbour_sum(L.beta, n, L.x.data(), i, j, k, c)) / d;
            }
        }
}

namespace {

inline int extent_of(Dims d, int axis) { return axis == 0 ? d.nx : axis == 1 ? d.ny : d.nz; }
inline std::size_t stride_of(Dims d, int axis) {
    return axis == 0 ? 1 : axis == 1 ? std::size_t(d.nx) : std::size_t(d.nx) * std::size_t(d.ny);
}

// One axis of the transpose of trilinear prolongation: dst (coarse along `axis`)
// gathers src's fine points 2I-1 .. 2I+2 with their prolongation weights.
void restrict_axis(const std::vector<float>& src, Dims sd, std::vector<float>& dst, Dims dd, int axis) {
    const int nf = extent_of(sd, axis), nc = extent_of(dd, axis);
    const std::size_t s_stride = stride_of(sd, axis);
    dst.resize(dd.count());
#pragma omp parallel for schedule(static) if (parallel_worth(sd.count()))
    for (int k = 0; k < dd.nz; ++k)
        for (int j = 0; j < dd.ny; ++j)
            for (int i = 0; i < dd.nx; ++i) {
                int c[3] = {i, j, k};
                const int I = c[axis];
                c[axis] = 0;
                const std::size_t base = std::size_t(c[0]) + std::size_t(sd.nx) * (std::size_t(c[1]) + std::size_t(sd.ny) * std::size_t(c[2]));
                float sum = 0.0f;
                for (int f = std::max(0, 2 * I - 1); f <= std::min(nf - 1, 2 * I + 2); ++f)
                    sum += weight(f, I, nc) * src[base + std::size_t(f) * s_stride];
                dst[std::size_t(i) + std::size_t(dd.nx) * (std::size_t(j) + std::size_t(dd.ny) * std::size_t(k))] = sum;
            }
}

// One axis of trilinear prolongation: dst (fine along `axis`) from src's parent and
// neighbour points.
void prolongate_axis(const std::vector<float>& src, Dims sd, std::vector<float>& dst, Dims dd, int axis) {
    const int nc = extent_of(sd, axis);
    const std::size_t s_stride = stride_of(sd, axis);
    dst.resize(dd.count());
#pragma omp parallel for schedule(static) if (parallel_worth(dd.count()))
    for (int k = 0; k < dd.nz; ++k)
        for (int j = 0; j < dd.ny; ++j)
            for (int i = 0; i < dd.nx; ++i) {
                int c[3] = {i, j, k};
                const int f = c[axis];
                c[axis] = 0;
                const std::size_t base = std::size_t(c[0]) + std::size_t(sd.nx) * (std::size_t(c[1]) + std::size_t(sd.ny) * std::size_t(c[2]));
                const int parent = f >> 1;
                const int other = (f & 1) ? parent + 1 : parent - 1;
                float value = weight(f, parent, nc) * src[base + std::size_t(parent) * s_stride];
                if (other >= 0 && other < nc) value += 0.25f * src[base + std::size_t(other) * s_stride];
                dst[std::size_t(i) + std::size_t(dd.nx) * (std::size_t(j) + std::size_t(dd.ny) * std::size_t(k))] = value;
            }
}

}  // namespace

// R = P^T / 8, one axis at a time (P is separable).
void PressureSolver::restrict_to(const Level& fine, Level& coarse) {
    const Dims f = fine.n, c = coarse.n;
    const Dims a{c.nx, f.ny, f.nz}, b{c.nx, c.ny, f.nz};
    restrict_axis(fine.r, f, tmp_a_, a, 0);
    restrict_axis(tmp_a_, a, tmp_b_, b, 1);
    restrict_axis(tmp_b_, b, coarse.b, c, 2);
    const std::size_t size = c.count();
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (std::size_t n = 0; n < size; ++n) coarse.b[n] = coarse.diag[n] > 0.0f ? 0.125f * coarse.b[n] : 0.0f;
}

void PressureSolver::prolongate_add(const Level& coarse, Level& fine) {
    const Dims f = fine.n, c = coarse.n;
    const Dims a{c.nx, c.ny, f.nz}, b{c.nx, f.ny, f.nz};
    prolongate_axis(coarse.x, c, tmp_a_, a, 2);
    prolongate_axis(tmp_a_, a, tmp_b_, b, 1);
    prolongate_axis(tmp_b_, b, tmp_c_, f, 0);
    const std::size_t size = f.count();
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (std::size_t n = 0; n < size; ++n)
        if (fine.diag[n] > 0.0f) fine.x[n] += tmp_c_[n];
}

// A symmetric V-cycle: red-black sweeps down, black-red sweeps up, so that the
// preconditioner is a symmetric positive definite operator (required by CG).
void PressureSolver::v_cycle(int level) {
    Level& L = levels_[std::size_t(level)];
    std::fill(L.x.begin(), L.x.end(), 0.0f);
    if (level + 1 == int(levels_.size())) {
        for (int s = 0; s < kCoarsestSweeps; ++s) { smooth(L, 0); smooth(L, 1); }
        for (int s = 0; s < kCoarsestSweeps; ++s) { smooth(L, 1); smooth(L, 0); }
        return;
    }
    for (int s = 0; s < kSmoothingSweeps; ++s) { smooth(L, 0); smooth(L, 1); }
    residual(L, L.x, L.b, L.r);
    Level& C = levels_[std::size_t(level + 1)];
    restrict_to(L, C);
    v_cycle(level + 1);
    prolongate_add(C, L);
    for (int s = 0; s < kSmoothingSweeps; ++s) { smooth(L, 1); smooth(L, 0); }
}

void PressureSolver::precondition(const std::vector<double>& r, std::vector<double>& z) {
    Level& L = levels_[0];
    const std::size_t size = r.size();
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (std::size_t c = 0; c < size; ++c) L.b[c] = float(r[c]);
    v_cycle(0);
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (std::size_t c = 0; c < size; ++c) z[c] = double(L.x[c]);
}

PressureSolveStats PressureSolver::solve(const std::vector<float>& b_in, std::vector<double>& p_out, double tolerance,
                                         int max_iterations) {
    // CG runs in double (the V-cycle in float): a float iterate cannot reach a
    // relative residual of 1e-6 on fine grids.
    PressureSolveStats stats;
    const Level& L0 = levels_[0];
    const std::size_t size = b_in.size();
    p_out.resize(size, 0.0);
    std::vector<double>&b = b_, &p = p_, &r = r_, &z = z_, &d = d_, &q = q_;
    for (std::vector<double>* v : {&b, &p, &r, &z, &d, &q}) v->resize(size);
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (std::size_t c = 0; c < size; ++c) {
        const bool in = L0.diag[c] > 0.0f;
        b[c] = in ? double(b_in[c]) : 0.0;
        p[c] = in ? p_out[c] : 0.0;
    }
    const double b_norm = std::sqrt(dot(b, b));
    if (b_norm == 0.0) {
        std::fill(p_out.begin(), p_out.end(), 0.0);
        return stats;
    }
    apply_level(L0, p, r);
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (std::size_t c = 0; c < size; ++c) r[c] = b[c] - r[c];
    double r_norm = std::sqrt(dot(r, r));
    stats.relative_residual = r_norm / b_norm;
    if (stats.relative_residual > tolerance) {
        precondition(r, z);
        d = z;
        double rz = dot(r, z);
        for (int it = 1; it <= max_iterations; ++it) {
            apply_level(L0, d, q);
            const double dq = dot(d, q);
            if (!(dq > 0.0)) break;
            const double alpha = rz / dq;
#pragma omp parallel for schedule(static) if (parallel_worth(size))
            for (std::size_t c = 0; c < size; ++c) {
                p[c] += alpha * d[c];
                r[c] -= alpha * q[c];
            }
            r_norm = std::sqrt(dot(r, r));
            stats.iterations = it;
            stats.relative_residual = r_norm / b_norm;
            if (stats.relative_residual <= tolerance) break;
            precondition(r, z);
            const double rz_new = dot(r, z);
            const double beta = rz_new / rz;
            rz = rz_new;
#pragma omp parallel for schedule(static) if (parallel_worth(size))
            for (std::size_t c = 0; c < size; ++c) d[c] = z[c] + beta * d[c];
        }
    }
    std::copy(p.begin(), p.end(), p_out.begin());
    return stats;
}

}  // namespace pyre::sim
