// The reaction front of Nguyen02 on a planar front in still fuel: it burns into the
// fuel at S, and the products leave it (rho_f/rho_h - 1) S faster along -n.
#include "support/sim_test_util.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace pyre::sim;
using pyre::sim::test::velocity;

namespace {

constexpr double kFrontSpeedTolerance = 0.02;     // relative to the fuel: within 2 % of S
constexpr double kProductsSpeedTolerance = 0.05;  // relative to the products, and the jump: 5 %
constexpr int kMinTravelCells = 20;               // the front is timed over at least this

// A column of n x 32 x n cells of dx, walls on the sides and floor, open top; still
// fuel fills the lowest 26 cells, products above. No buoyancy, confinement or
// cooling: only the front drives flow.
Scene planar_front_scene(double S, double rho_f, double rho_h, int n = 4, double dx_m = 1.0 / 32.0) {
    Scene s;
    s.name = "planar front";
    s.cells = {n, 32, n};
    s.cell_size_m = dx_m;
    s.open_sides = false;
    s.flame_speed_m_per_s = S;
    s.rho_fuel_kg_per_m3 = rho_f;
    s.rho_hot_kg_per_m3 = rho_h;
    s.buoyancy_alpha_m_per_s2_K = 0.0;
    s.vorticity_eps_fuel = 0.0;
    s.vorticity_eps_hot = 0.0;
    s.cooling_c_T_per_s = 0.0;
    s.fps = 24.0;
    s.pressure_tolerance = 1e-6;
    FuelSource slab;
    slab.shape = SourceShape::Box;
    slab.centre_m = {0.0, 0.0, 0.0};
    slab.half_size_m = {10.0, 26.0 * s.cell_size_m, 10.0};  // its only face inside the box: y = 26 cells
    s.initial_fuel.push_back(slab);
    return s;
}

// Mean over the columns of the front's height and of v well inside each gas.
struct ColumnMeans {
    double front_m = 0, fuel_v_m_per_s = 0, products_v_m_per_s = 0;
};
ColumnMeans column_means(const FireSolver& solver) {
    const FrameFields f = solver.fields();
    const Dims c = f.phi.dims();
    const double h = f.phi.h_m();
    ColumnMeans m;
    for (int k = 0; k < c.nz; ++k)
        for (int i = 0; i < c.nx; ++i) {
            int j = 0;
            while (j + 1 < c.ny && !(f.phi(i, j, k) > 0.0f && f.phi(i, j + 1, k) <= 0.0f)) ++j;
            REQUIRE(j + 1 < c.ny);
            const float a = f.phi(i, j, k), b = f.phi(i, j + 1, k);
            m.front_m += (j + 0.5 + double(a) / double(a - b)) * h;
            m.fuel_v_m_per_s += double(f.u.cell_centred(i, j / 2, k)[1]);
            m.products_v_m_per_s += double(f.u.cell_centred(i, std::min(j + 6, c.ny - 1), k)[1]);
        }
    const double columns = double(c.nx) * c.nz;
    return {m.front_m / columns, m.fuel_v_m_per_s / columns, m.products_v_m_per_s / columns};
}

struct FrontMeasurement {
    double travel_cells;
    double front_speed_rel_fuel_m_per_s;      // v_fuel - dy_front/dt (n = -y): S
    double front_speed_rel_products_m_per_s;  // v_products - dy_front/dt: (rho_f/rho_h) S
    double fuel_v_m_per_s, products_v_m_per_s;
};

// Times the front from frame 2 until it has travelled kMinTravelCells cells.
FrontMeasurement measure(const Scene& scene) {
    FireSolver solver(scene);
    for (int f = 0; f < 2; ++f) solver.advance_frame();
    const ColumnMeans start = column_means(solver);
    const double t0 = solver.time_s(), h = scene.cell_size_m;
    ColumnMeans now = start;
    while ((start.front_m - now.front_m) / h < kMinTravelCells + 0.5 && solver.frames_done() < 2000) {
        solver.advance_frame();
        now = column_means(solver);
        if (scene.flame_speed_m_per_s == 0.0) break;
    }
    const double D = (now.front_m - start.front_m) / (solver.time_s() - t0);
    return {(start.front_m - now.front_m) / h, now.fuel_v_m_per_s - D, now.products_v_m_per_s - D,
            now.fuel_v_m_per_s, now.products_v_m_per_s};
}

}  // namespace

TEST_CASE("a planar front burns at S into still fuel, and the products leave it at (rho_f/rho_h) S",
          "[sim][front]") {
    const double rho_f = 1.0, rho_h = 0.2, K = rho_f / rho_h - 1.0;
    for (int n : {32, 64})
        for (double S : {0.1, 0.3}) {
            // A box 1 m wide: cells of 1/n m.
            const FrontMeasurement m = measure(planar_front_scene(S, rho_f, rho_h, n, 1.0 / n));
            INFO(n << " cells across, S = " << S << ": front travelled " << m.travel_cells << " cells; speed "
                   << m.front_speed_rel_fuel_m_per_s << " m/s relative to the fuel, "
                   << m.front_speed_rel_products_m_per_s << " relative to the products; fuel v " << m.fuel_v_m_per_s
                   << ", products v " << m.products_v_m_per_s);
            CHECK(m.travel_cells >= kMinTravelCells);
            CHECK(std::fabs(m.fuel_v_m_per_s) < 1e-3 * S);
            CHECK(m.front_speed_rel_fuel_m_per_s == Approx(S).epsilon(kFrontSpeedTolerance));
            CHECK(m.front_speed_rel_products_m_per_s == Approx(rho_f / rho_h * S).epsilon(kProductsSpeedTolerance));
            CHECK(m.products_v_m_per_s - m.fuel_v_m_per_s == Approx(K * S).epsilon(kProductsSpeedTolerance));
        }
}

TEST_CASE("S = 0 or rho_f = rho_h reduces the two gases to plain incompressible smoke", "[sim][front]") {
    SECTION("S = 0: the front is a material surface and nothing expands") {
        FireSolver solver(planar_front_scene(0.0, 1.0, 0.2));
        const double y0 = column_means(solver).front_m;
        for (int f = 0; f < 6; ++f) solver.advance_frame();
        const double y1 = column_means(solver).front_m;
        CHECK(std::fabs(y1 - y0) < 1e-4);
        for (int j = 0; j < 32; j += 5) CHECK(std::fabs(velocity(solver, 2, j, 2).y()) < 1e-6f);
    }
    SECTION("rho_f = rho_h: the front still burns at S but the gas does not move") {
        const double S = 0.5;
        const FrontMeasurement m = measure(planar_front_scene(S, 1.0, 1.0));
        CHECK(std::fabs(m.products_v_m_per_s) < 1e-6);
        CHECK(std::fabs(m.fuel_v_m_per_s) < 1e-6);
        CHECK(m.front_speed_rel_fuel_m_per_s == Approx(S).epsilon(kFrontSpeedTolerance));
    }
}
