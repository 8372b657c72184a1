#pragma once
// The pressure Poisson solve: multigrid-preconditioned conjugate gradient (MGPCG,
// McAdams, Sifakis & Teran 2010) for the variable-coefficient operator
//   (A p)_c = sum over the faces f of cell c of beta_f (p_c - p_neighbour) / h^2,
// beta = 1/rho on each face (Liu, Fedkiw & Kang 2000 across the front). A face with
// beta = 0 couples nothing (a wall, or a face with prescribed velocity); a boundary
// face with beta > 0 is open (p = 0 outside, Dirichlet). A is symmetric positive
// definite when at least one open face reaches every connected set of cells.
#include "sim/mac_grid.hpp"

#include <array>
#include <vector>

namespace pyre::sim {

struct PressureSolveStats {
    int iterations = 0;
    double relative_residual = 0.0;  // ||b - A p||_2 / ||b||_2 reached
};

class PressureSolver {
public:
    // Sets the operator: beta[axis] on face_dims(cells, axis). Builds the multigrid
    // hierarchy (face coefficients averaged 2x2 onto each coarse face).
    void set_operator(Dims cells, float h_m, const std::array<std::vector<float>, 3>& beta);

    // Solves A p = b to ||r|| <= tolerance * ||b||, starting from p (warm start).
    // Cells with no coupled face are left at p = 0. Bitwise repeatable for a given
    // thread count (deterministic reductions).
    PressureSolveStats solve(const std::vector<float>& b, std::vector<double>& p, double tolerance,
                             int max_iterations = 200);

    // y = A x on the finest level.
    void apply(const std::vector<float>& x, std::vector<float>& y) const;
    void apply(const std::vector<double>& x, std::vector<double>& y) const;
    // y = A x on the finest level; returns x.y (deterministic, as dot()).
    double apply_dot(const std::vector<double>& x, std::vector<double>& y) const;
    int levels() const { return int(levels_.size()); }

private:
    struct Level {
        Dims n;
        float h_m = 1.0f;
        std::array<std::vector<float>, 3> beta;
        std::vector<float> diag;      // sum of beta over the six faces; 0: not in the solve
        std::vector<float> inv_diag;  // 1 / diag (0 where diag is 0): the smoother multiplies
        std::vector<float> x, b, r;
    };
    template <typename T>
    void apply_level(const Level& L, const std::vector<T>& x, std::vector<T>& y) const;
    void residual(const Level& L, const std::vector<float>& x, const std::vector<float>& b,
                  std::vector<float>& r) const;
    // Red (0) or black (1) Gauss-Seidel half-sweep of plane k.
    void smooth_plane(Level& L, int k, int colour) const;
    // A sweep: the half-sweeps of `first`, then of 1 - first, fused; from_zero: from
    // x = 0 (first must be 0).
    void smooth_pair(Level& L, int first, bool from_zero = false) const;
    void smooth_plane_from_zero(Level& L, int k) const;  // x = 0, then smooth_plane(L, k, 0)
    void restrict_to(const Level& fine, Level& coarse);
    void prolongate_add(const Level& coarse, Level& fine);
    void v_cycle(int level);
    double precondition(const std::vector<double>& r, std::vector<double>& z);  // z = M^-1 r; returns r.z

    std::vector<Level> levels_;
    std::vector<double> b_, p_, r_, z_, d_, q_;  // CG vectors, kept between solves
    std::vector<float> tmp_a_, tmp_b_, tmp_c_;     // separable transfer passes
    // A row of zeros as wide as the finest level: the neighbour row outside the box.
    std::vector<float> zeros_f_;
    std::vector<double> zeros_d_;
    template <typename T>
    const T* zero_row() const;
};

// Deterministic dot product (fixed partition per thread, partials summed in order).
template <typename T>
double dot(const std::vector<T>& a, const std::vector<T>& b);

}  // namespace pyre::sim
