// The two-phase projection (ghost fluid + MGPCG): divergence free in each phase, the
// Nguyen02 jump conditions across the front, and multigrid iterations that do not
// grow with resolution.
#include "sim/ghost_fluid.hpp"
#include "sim/pressure_solver.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace pyre::sim;

namespace {

constexpr double kTolerance = 1e-6;  // MGPCG relative residual for these tests

// Floor and sides are walls, the top open: the column of the planar-front test.
FluidBoundary column_boundary(Dims cells) {
    FluidBoundary b;
    b.solid_cell.assign(cells.count(), 0);
    for (int a = 0; a < 3; ++a) {
        const Dims fd = face_dims(cells, a);
        b.fixed[a].assign(fd.count(), 0);
        for (int k = 0; k < fd.nz; ++k)
            for (int j = 0; j < fd.ny; ++j)
                for (int i = 0; i < fd.nx; ++i) {
                    const int idx[3] = {i, j, k};
                    const int ext[3] = {cells.nx, cells.ny, cells.nz};
                    const bool low = idx[a] == 0, high = idx[a] == ext[a];
                    const std::size_t f = std::size_t(i) + std::size_t(fd.nx) * (std::size_t(j) + std::size_t(fd.ny) * std::size_t(k));
                    if ((a != 1 && (low || high)) || (a == 1 && low)) b.fixed[a][f] = kWallFace;
                }
    }
    return b;
}

// A smooth, non-solenoidal velocity field (m/s), zero on the walls.
void wavy_velocity(MacGrid& u) {
    for (int a = 0; a < 3; ++a) {
        Field3& c = u.component(a);
        const Dims d = c.dims();
        for (int k = 0; k < d.nz; ++k)
            for (int j = 0; j < d.ny; ++j)
                for (int i = 0; i < d.nx; ++i) {
                    const double x = (i + c.offset()[0]) * c.h_m(), y = (j + c.offset()[1]) * c.h_m(),
                                 z = (k + c.offset()[2]) * c.h_m();
                    c(i, j, k) = float(std::sin(3.1 * x + a) * std::cos(2.3 * y) * std::sin(1.7 * z + 0.5 * a));
                }
    }
}

}  // namespace

TEST_CASE("projection: each phase is divergence free, with the expansion only at the front", "[sim][projection]") {
    const Dims cells{16, 24, 16};
    const float dx = 1.0f / 16.0f;
    // A tilted planar front: fuel below it, n = grad phi / |grad phi| into the fuel.
    Field3 phi(cells, dx, {0.5f, 0.5f, 0.5f});
    const double nrm[3] = {0.3, -1.0, 0.2};
    const double len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
    for (int k = 0; k < cells.nz; ++k)
        for (int j = 0; j < cells.ny; ++j)
            for (int i = 0; i < cells.nx; ++i) {
                const double x = (i + 0.5) * double(dx) - 0.5, y = (j + 0.5) * double(dx) - 0.75, z = (k + 0.5) * double(dx) - 0.5;
                phi(i, j, k) = float((nrm[0] * x + nrm[1] * y + nrm[2] * z) / len);
            }
    FrontProperties front;
    front.S_m_per_s = 0.4f;
    front.rho_f_kg_per_m3 = 1.0f;
    front.rho_h_kg_per_m3 = 0.25f;
    const FluidBoundary boundary = column_boundary(cells);
    FacePhases faces;
    NormalField normals;
    level_set_normals(phi, 8.0f * dx, normals);
    classify_faces(phi, normals, front, 8.0f * dx, boundary, faces);
    MacGrid u(cells, dx);
    wavy_velocity(u);
    for (int a = 0; a < 3; ++a)
        for (std::size_t f = 0; f < boundary.fixed[a].size(); ++f)
            if (boundary.fixed[a][f]) u.component(a)[f] = 0.0f;

    std::vector<float> div_before;
    phase_divergence(u, faces, phi, boundary, div_before);
    double max_before = 0;
    for (float d : div_before) max_before = std::max(max_before, double(std::fabs(d)));

    PressureSolver solver;
    ProjectionWorkspace ws;
    std::vector<double> p(cells.count(), 0.0);
    const float dt = 0.01f;
    const ProjectionResult r = project(u, phi, faces, boundary, front, dt, kTolerance, solver, p, ws);
    INFO("MGPCG iterations " << r.solve.iterations << ", relative residual " << r.solve.relative_residual);
    CHECK(r.solve.relative_residual <= kTolerance);

    // Own-phase divergence (ghost values across the front) vanishes everywhere ...
    std::vector<float> div_after;
    phase_divergence(u, faces, phi, boundary, div_after);
    double max_after = 0;
    for (float d : div_after) max_after = std::max(max_after, double(std::fabs(d)));
    CHECK(max_after < 1e-4 * max_before);

    // ... and the plain divergence of the stored velocities is the same as the
    // own-phase one away from the front, while the cells the front crosses expand
    // the gas: the total outflow is K S times the front's area (Nguyen02 Eq. 4).
    const double K = double(front.K()), S = double(front.S_m_per_s);
    double outflow_m3_per_s = 0;
    double max_plain_away = 0;
    for (int k = 0; k < cells.nz; ++k)
        for (int j = 0; j < cells.ny; ++j)
            for (int i = 0; i < cells.nx; ++i) {
                const double div = double(u.component(0)(i + 1, j, k) - u.component(0)(i, j, k) +
                                          u.component(1)(i, j + 1, k) - u.component(1)(i, j, k) +
                                          u.component(2)(i, j, k + 1) - u.component(2)(i, j, k)) /
                                   double(dx);
                outflow_m3_per_s += div * double(dx) * double(dx) * double(dx);
                if (std::fabs(phi(i, j, k)) > 2.0f * dx) max_plain_away = std::max(max_plain_away, std::fabs(div));
            }
    CHECK(max_plain_away < 1e-4 * max_before);
    // The front crosses the whole 1 x 1 m cross-section: area = 1 / |n_y|.
    const double area_m2 = 1.0 * 1.0 * len / std::fabs(nrm[1]);
    CHECK(outflow_m3_per_s == Approx(K * S * area_m2).epsilon(0.02));
}

TEST_CASE("projection: the pressure jump p_h - p_f = -(rho_f/rho_h - 1) rho_f S^2 holds across the front",
          "[sim][projection]") {
    // Still fuel below a horizontal front, products above already leaving at K S:
    // the discrete solution keeps the velocities and puts exactly the jump between
    // the two constant pressures (p = 0 at the open top).
    const Dims cells{4, 32, 4};
    const float dx = 1.0f / 32.0f;
    Field3 phi(cells, dx, {0.5f, 0.5f, 0.5f});
    const float y_front = 0.4f + 0.3f * dx;
    for (int k = 0; k < cells.nz; ++k)
        for (int j = 0; j < cells.ny; ++j)
            for (int i = 0; i < cells.nx; ++i) phi(i, j, k) = y_front - (float(j) + 0.5f) * dx;
    FrontProperties front;
    front.S_m_per_s = 0.5f;
    front.rho_f_kg_per_m3 = 1.2f;
    front.rho_h_kg_per_m3 = 0.3f;
    const float KS = front.K() * front.S_m_per_s;
    const FluidBoundary boundary = column_boundary(cells);
    FacePhases faces;
    NormalField normals;
    level_set_normals(phi, 6.0f * dx, normals);
    classify_faces(phi, normals, front, 6.0f * dx, boundary, faces);
    MacGrid u(cells, dx);
    Field3& v = u.component(1);
    for (int k = 0; k < cells.nz; ++k)
        for (int j = 1; j <= cells.ny; ++j)
            for (int i = 0; i < cells.nx; ++i)
                v(i, j, k) = faces.fuel[1][v.index(i, j, k)] ? 0.0f : KS;
    const MacGrid before = u;
    PressureSolver solver;
    ProjectionWorkspace ws;
    std::vector<double> p(cells.count(), 0.0);
    project(u, phi, faces, boundary, front, 0.01f, kTolerance, solver, p, ws);
    const double jump_expected = double(front.pressure_jump_Pa());  // p_h - p_f
    for (int j = 0; j < cells.ny; ++j) {
        const double p_cell = p[phi.index(1, j, 2)];
        if (phi(1, j, 2) > 0.0f) CHECK(-p_cell == Approx(jump_expected).epsilon(1e-3));
        else CHECK(std::fabs(p_cell) < 1e-4 * std::fabs(jump_expected));
    }
    for (std::size_t f = 0; f < v.data().size(); ++f)
        CHECK(std::fabs(v[f] - before.component(1)[f]) < 1e-5f * KS);
}

TEST_CASE("MGPCG iterations do not grow with resolution", "[sim][projection][mgpcg]") {
    int iterations[3] = {0, 0, 0};
    int level = 0;
    for (int n : {16, 32, 64}) {
        const Dims cells{n, n, n};
        const float h = 1.0f / float(n);
        std::array<std::vector<float>, 3> beta;
        for (int a = 0; a < 3; ++a) {
            const Dims fd = face_dims(cells, a);
            beta[a].assign(fd.count(), 1.0f);
            // Floor is a wall; inside, a ball of density 5 (1/rho jumps by 5).
            for (int k = 0; k < fd.nz; ++k)
                for (int j = 0; j < fd.ny; ++j)
                    for (int i = 0; i < fd.nx; ++i) {
                        const std::size_t f = std::size_t(i) + std::size_t(fd.nx) * (std::size_t(j) + std::size_t(fd.ny) * std::size_t(k));
                        if (a == 1 && j == 0) beta[a][f] = 0.0f;
                        const double hd = double(h);
                        const double x = (i + (a == 0 ? 0.0 : 0.5)) * hd - 0.5, y = (j + (a == 1 ? 0.0 : 0.5)) * hd - 0.4,
                                     z = (k + (a == 2 ? 0.0 : 0.5)) * hd - 0.5;
                        if (x * x + y * y + z * z < 0.04) beta[a][f] *= 0.2f;
                    }
        }
        PressureSolver solver;
        solver.set_operator(cells, h, beta);
        std::vector<float> b(cells.count());
        std::vector<double> p(cells.count(), 0.0);
        for (std::size_t c = 0; c < b.size(); ++c) b[c] = float(std::sin(0.37 * double(c)) + 0.1);  // rough RHS
        const PressureSolveStats s = solver.solve(b, p, kTolerance);
        CHECK(s.relative_residual <= kTolerance);
        iterations[level++] = s.iterations;
        // The residual the solver reports is the true one (in double).
        std::vector<double> Ap;
        solver.apply(p, Ap);
        double rr = 0, bb = 0;
        for (std::size_t c = 0; c < b.size(); ++c) {
            rr += (double(b[c]) - Ap[c]) * (double(b[c]) - Ap[c]);
            bb += double(b[c]) * double(b[c]);
        }
        CHECK(std::sqrt(rr / bb) <= 2.0 * kTolerance);
    }
    INFO("iterations at 16^3, 32^3, 64^3: " << iterations[0] << ", " << iterations[1] << ", " << iterations[2]);
    CHECK(iterations[2] <= iterations[0] + 4);
    CHECK(iterations[2] <= 30);
}
