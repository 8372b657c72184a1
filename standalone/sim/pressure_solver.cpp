#include "sim/pressure_solver.hpp"

#include <omp.h>

#include <cmath>

namespace pyre::sim {

namespace {

constexpr int kSmoothingSweeps = 2;   // red-black Gauss-Seidel sweeps before and after
constexpr int kCoarseSmoothingSweeps = 4;  // the same below the finest level (an eighth the cost each)
constexpr int kCoarsestSweeps = 24;   // symmetric sweeps on the coarsest level
constexpr int kCoarsestMaxDim = 4;    // stop coarsening at this size

// One row (j, k) of a level's 7-point stencil: its x values, those of the four
// neighbouring rows (a row of zeros where the neighbour lies outside the box: p = 0
// there) and the face coefficients. sum(i) is sum over the six faces of beta x_neighbour.
template <typename T>
struct StencilRow {
    const T *x, *x_ym, *x_yp, *x_zm, *x_zp;
    const float *beta_x, *beta_ylo, *beta_yhi, *beta_zlo, *beta_zhi;
    int nx;

    StencilRow(const std::array<std::vector<float>, 3>& beta, Dims n, const T* x_all, const T* zeros, int j, int k) {
        const std::size_t row = std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k));
        const std::size_t sy = std::size_t(n.nx), sz = std::size_t(n.nx) * std::size_t(n.ny);
        nx = n.nx;
        x = x_all + row;
        x_ym = j > 0 ? x - sy : zeros;
        x_yp = j < n.ny - 1 ? x + sy : zeros;
        x_zm = k > 0 ? x - sz : zeros;
        x_zp = k < n.nz - 1 ? x + sz : zeros;
        beta_x = beta[0].data() + std::size_t(n.nx + 1) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k));
        beta_ylo = beta[1].data() + std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny + 1) * std::size_t(k));
        beta_yhi = beta_ylo + n.nx;
        beta_zlo = beta[2].data() + row;  // z-faces share the cell layout for k < nz
        beta_zhi = beta_zlo + sz;
    }
    T sum(int i) const {
        T s = 0;
        if (i > 0) s += T(beta_x[i]) * x[i - 1];
        if (i < nx - 1) s += T(beta_x[i + 1]) * x[i + 1];
        s += T(beta_ylo[i]) * x_ym[i];
        s += T(beta_yhi[i]) * x_yp[i];
        s += T(beta_zlo[i]) * x_zm[i];
        s += T(beta_zhi[i]) * x_zp[i];
        return s;
    }
};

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

namespace {

// sum over threads of partial(begin, end), [0, size) split evenly by thread and the
// partials added in thread order: bitwise repeatable for a given thread count.
// `points`: the work's size for the one-thread cutoff (default: size).
template <typename Partial>
double sum_in_order(std::size_t size, Partial partial, std::size_t points = 0) {
    const int threads = parallel_worth(std::max(size, points)) ? omp_get_max_threads() : 1;
    std::vector<double> partials(std::size_t(threads) * 8, 0.0);  // a cache line apart
#pragma omp parallel num_threads(threads)
    {
        const int t = omp_get_thread_num();
        const int nt = omp_get_num_threads();
        partials[std::size_t(t) * 8] =
            partial(size * std::size_t(t) / std::size_t(nt), size * std::size_t(t + 1) / std::size_t(nt));
    }
    double sum = 0.0;
    for (int t = 0; t < threads; ++t) sum += partials[std::size_t(t) * 8];
    return sum;
}

}  // namespace

template <typename T>
double dot(const std::vector<T>& a, const std::vector<T>& b) {
    return sum_in_order(a.size(), [&](std::size_t begin, std::size_t end) {
        double s = 0.0;
        for (std::size_t n = begin; n < end; ++n) s += double(a[n]) * double(b[n]);
        return s;
    });
}
template double dot(const std::vector<float>&, const std::vector<float>&);
template double dot(const std::vector<double>&, const std::vector<double>&);

template <>
const float* PressureSolver::zero_row<float>() const { return zeros_f_.data(); }
template <>
const double* PressureSolver::zero_row<double>() const { return zeros_d_.data(); }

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
    zeros_f_.assign(std::size_t(cells.nx), 0.0f);
    zeros_d_.assign(std::size_t(cells.nx), 0.0);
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
        L.inv_diag.resize(n.count());
#pragma omp parallel for schedule(static) if (parallel_worth(n.count()))
        for (int k = 0; k < n.nz; ++k)
            for (int j = 0; j < n.ny; ++j)
                for (int i = 0; i < n.nx; ++i) {
                    const float d = L.beta[0][face_index(n, 0, i, j, k)] + L.beta[0][face_index(n, 0, i + 1, j, k)] +
                                    L.beta[1][face_index(n, 1, i, j, k)] + L.beta[1][face_index(n, 1, i, j + 1, k)] +
                                    L.beta[2][face_index(n, 2, i, j, k)] + L.beta[2][face_index(n, 2, i, j, k + 1)];
                    const std::size_t c = std::size_t(i) + std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k));
                    L.diag[c] = d;
                    L.inv_diag[c] = d > 0.0f ? 1.0f / d : 0.0f;
                }
        L.x.resize(n.count());  // every entry is written before it is read
        L.b.resize(n.count());
        L.r.resize(n.count());
    }
}

namespace {

// (A x) on row (j, k) of a level, into y's row.
template <typename T>
void apply_row(const std::array<std::vector<float>, 3>& beta, const std::vector<float>& diag_all, Dims n,
               const T* x, const T* zeros, T inv_h2, int j, int k, T* y) {
    const StencilRow<T> row(beta, n, x, zeros, j, k);
    const std::size_t c0 = std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k));
    const float* diag = diag_all.data() + c0;
    T* out = y + c0;
    for (int i = 0; i < n.nx; ++i) {
        const float d = diag[i];
        out[i] = d > 0.0f ? (T(d) * row.x[i] - row.sum(i)) * inv_h2 : T(0);
    }
}

}  // namespace

template <typename T>
void PressureSolver::apply_level(const Level& L, const std::vector<T>& x, std::vector<T>& y) const {
    const Dims n = L.n;
    const T inv_h2 = T(1) / (T(L.h_m) * T(L.h_m));
    y.resize(n.count());
#pragma omp parallel for schedule(static) if (parallel_worth(n.count()))
    for (int k = 0; k < n.nz; ++k)
        for (int j = 0; j < n.ny; ++j) apply_row(L.beta, L.diag, n, x.data(), zero_row<T>(), inv_h2, j, k, y.data());
}

double PressureSolver::apply_dot(const std::vector<double>& x, std::vector<double>& y) const {
    const Level& L = levels_[0];
    const Dims n = L.n;
    const double inv_h2 = 1.0 / (double(L.h_m) * double(L.h_m));
    y.resize(n.count());
    // z-planes split by thread; each thread's x.y over its planes, summed in order.
    const auto planes = [&](std::size_t k_begin, std::size_t k_end) {
        double xy = 0.0;
        for (int k = int(k_begin); k < int(k_end); ++k)
            for (int j = 0; j < n.ny; ++j) {
                apply_row(L.beta, L.diag, n, x.data(), zero_row<double>(), inv_h2, j, k, y.data());
                const std::size_t c0 = std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k));
                for (std::size_t c = c0; c < c0 + std::size_t(n.nx); ++c) xy += x[c] * y[c];
            }
        return xy;
    };
    return sum_in_order(std::size_t(n.nz), planes, n.count());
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

void PressureSolver::smooth_plane_from_zero(Level& L, int k) const {
    // smooth_plane(L, k, 0) on x = 0: the red cells' neighbours are all black, i.e. zero.
    const Dims n = L.n;
    const float h2 = L.h_m * L.h_m;
    for (int j = 0; j < n.ny; ++j) {
        const std::size_t c0 = std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k));
        const float* inv_diag = L.inv_diag.data() + c0;
        const float* b = L.b.data() + c0;
        float* x = L.x.data() + c0;
        const int red = (j + k) & 1;
        for (int i = 0; i < n.nx; ++i) x[i] = (i & 1) == red ? h2 * b[i] * inv_diag[i] : 0.0f;
    }
}

void PressureSolver::smooth_plane(Level& L, int k, int colour) const {
    const Dims n = L.n;
    const float h2 = L.h_m * L.h_m;
    const float* zeros = zero_row<float>();
    for (int j = 0; j < n.ny; ++j) {
        const StencilRow<float> row(L.beta, n, L.x.data(), zeros, j, k);
        const std::size_t c0 = std::size_t(n.nx) * (std::size_t(j) + std::size_t(n.ny) * std::size_t(k));
        const float* inv_diag = L.inv_diag.data() + c0;
        const float* b = L.b.data() + c0;
        float* x = L.x.data() + c0;
        // Cells outside the solve have inv_diag = 0 and stay at x = 0.
        for (int i = (j + k + colour) & 1; i < n.nx; i += 2) x[i] = (h2 * b[i] + row.sum(i)) * inv_diag[i];
    }
}

void PressureSolver::smooth_pair(Level& L, int first, bool from_zero) const {
    // The half-sweeps of `first` then of 1 - first in one pass over memory: plane k - 1's
    // second half-sweep follows plane k's first, when all its neighbours of the first
    // colour are final and the last reader of its old values has run. Each thread takes
    // a block of planes; the planes at its block's ends wait for the neighbouring
    // blocks (a barrier). The result equals the two separate half-sweeps bitwise.
    const int second = 1 - first, nz = L.n.nz;
    const int threads = parallel_worth(L.n.count()) ? omp_get_max_threads() : 1;
#pragma omp parallel num_threads(threads)
    {
        const int t = omp_get_thread_num(), nt = omp_get_num_threads();
        const int k0 = nz * t / nt, k1 = nz * (t + 1) / nt;
        for (int k = k0; k < k1; ++k) {
            if (from_zero)
                smooth_plane_from_zero(L, k);
            else
                smooth_plane(L, k, first);
            if (k - 1 > k0) smooth_plane(L, k - 1, second);
        }
#pragma omp barrier
        if (k1 > k0) smooth_plane(L, k0, second);
        if (k1 - 1 > k0) smooth_plane(L, k1 - 1, second);
    }
}

namespace {

// One axis of the transpose of trilinear prolongation: coarse point I gathers fine
// points 2I-1 .. 2I+2 with their prolongation weights (weight()).
void restrict_axis(const std::vector<float>& src, Dims sd, std::vector<float>& dst, Dims dd, int axis) {
    const AxisView s = view_along(sd, axis), d = view_along(dd, axis);
    const int nf = s.along, nc = d.along;
    dst.resize(dd.count());
    if (s.inner == 1) {  // along x: one row at a time, the taps fixed per coarse point
#pragma omp parallel for schedule(static) if (parallel_worth(sd.count()))
        for (long row = 0; row < long(d.outer); ++row) {
            const float* in = src.data() + std::size_t(row) * std::size_t(nf);
            float* out = dst.data() + std::size_t(row) * std::size_t(nc);
            for (int I = 0; I < nc; ++I) {
                if (I > 0 && I < nc - 1 && 2 * I + 2 < nf) {  // interior: weights 1/4 3/4 3/4 1/4
                    out[I] = 0.25f * in[2 * I - 1] + 0.75f * in[2 * I] + 0.75f * in[2 * I + 1] + 0.25f * in[2 * I + 2];
                    continue;
                }
                float sum = 0.0f;
                for (int f = std::max(0, 2 * I - 1); f <= std::min(nf - 1, 2 * I + 2); ++f) sum += weight(f, I, nc) * in[f];
                out[I] = sum;
            }
        }
        return;
    }
    const long lines = long(d.outer) * nc;
#pragma omp parallel for schedule(static) if (parallel_worth(sd.count()))
    for (long line = 0; line < lines; ++line) {
        const std::size_t o = std::size_t(line / nc);
        const int I = int(line % nc);
        float* out = dst.data() + (o * std::size_t(nc) + std::size_t(I)) * d.inner;
        const int f0 = std::max(0, 2 * I - 1), f1 = std::min(nf - 1, 2 * I + 2);
        float w[4];
        const float* in[4];
        int taps = 0;
        for (int f = f0; f <= f1; ++f, ++taps) {
            w[taps] = weight(f, I, nc);
            in[taps] = src.data() + (o * std::size_t(nf) + std::size_t(f)) * s.inner;
        }
        for (std::size_t n = 0; n < d.inner; ++n) {
            float sum = 0.0f;
            for (int t = 0; t < taps; ++t) sum += w[t] * in[t][n];
            out[n] = sum;
        }
    }
}

// One axis of trilinear prolongation: fine point f from its parent coarse point and
// the neighbour on f's side.
void prolongate_axis(const std::vector<float>& src, Dims sd, std::vector<float>& dst, Dims dd, int axis) {
    const AxisView s = view_along(sd, axis), d = view_along(dd, axis);
    const int nc = s.along, nf = d.along;
    dst.resize(dd.count());
    if (s.inner == 1) {  // along x: one row at a time
#pragma omp parallel for schedule(static) if (parallel_worth(dd.count()))
        for (long row = 0; row < long(d.outer); ++row) {
            const float* in = src.data() + std::size_t(row) * std::size_t(nc);
            float* out = dst.data() + std::size_t(row) * std::size_t(nf);
            for (int f = 0; f < nf; ++f) {
                const int parent = f >> 1;
                const int other = (f & 1) ? parent + 1 : parent - 1;
                float value = weight(f, parent, nc) * in[parent];
                if (other >= 0 && other < nc) value += 0.25f * in[other];
                out[f] = value;
            }
        }
        return;
    }
    const long lines = long(d.outer) * nf;
#pragma omp parallel for schedule(static) if (parallel_worth(dd.count()))
    for (long line = 0; line < lines; ++line) {
        const std::size_t o = std::size_t(line / nf);
        const int f = int(line % nf);
        const int parent = f >> 1;
        const int other = (f & 1) ? parent + 1 : parent - 1;
        const bool other_inside = other >= 0 && other < nc;
        const float w_parent = weight(f, parent, nc);
        const float* p = src.data() + (o * std::size_t(nc) + std::size_t(parent)) * s.inner;
        const float* q = src.data() + (o * std::size_t(nc) + std::size_t(other_inside ? other : parent)) * s.inner;
        float* out = dst.data() + (o * std::size_t(nf) + std::size_t(f)) * d.inner;
        if (other_inside)
            for (std::size_t n = 0; n < d.inner; ++n) out[n] = w_parent * p[n] + 0.25f * q[n];
        else
            for (std::size_t n = 0; n < d.inner; ++n) out[n] = w_parent * p[n];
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
    // The cycle starts from x = 0: its first red half-sweep sets x without reading it.
    if (level + 1 == int(levels_.size())) {
        smooth_pair(L, 0, true);
        for (int s = 1; s < kCoarsestSweeps; ++s) smooth_pair(L, 0);
        for (int s = 0; s < kCoarsestSweeps; ++s) smooth_pair(L, 1);
        return;
    }
    const int sweeps = level == 0 ? kSmoothingSweeps : kCoarseSmoothingSweeps;
    smooth_pair(L, 0, true);
    for (int s = 1; s < sweeps; ++s) smooth_pair(L, 0);
    residual(L, L.x, L.b, L.r);
    Level& C = levels_[std::size_t(level + 1)];
    restrict_to(L, C);
    v_cycle(level + 1);
    prolongate_add(C, L);
    for (int s = 0; s < sweeps; ++s) smooth_pair(L, 1);
}

double PressureSolver::precondition(const std::vector<double>& r, std::vector<double>& z) {
    Level& L = levels_[0];
    const std::size_t size = r.size();
#pragma omp parallel for schedule(static) if (parallel_worth(size))
    for (std::size_t c = 0; c < size; ++c) L.b[c] = float(r[c]);
    v_cycle(0);
    return sum_in_order(size, [&](std::size_t begin, std::size_t end) {
        double rz = 0.0;
        for (std::size_t c = begin; c < end; ++c) {
            z[c] = double(L.x[c]);
            rz += r[c] * z[c];
        }
        return rz;
    });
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
        double rz = precondition(r, z);
        d = z;
        for (int it = 1; it <= max_iterations; ++it) {
            const double dq = apply_dot(d, q);  // q = A d
            if (!(dq > 0.0)) break;
            const double alpha = rz / dq;
            r_norm = std::sqrt(sum_in_order(size, [&](std::size_t begin, std::size_t end) {
                double rr = 0.0;
                for (std::size_t c = begin; c < end; ++c) {
                    p[c] += alpha * d[c];
                    r[c] -= alpha * q[c];
                    rr += r[c] * r[c];
                }
                return rr;
            }));
            stats.iterations = it;
            stats.relative_residual = r_norm / b_norm;
            if (stats.relative_residual <= tolerance) break;
            const double rz_new = precondition(r, z);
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
