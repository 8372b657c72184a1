// The reaction front of Nguyen02 on a planar front in still fuel: it burns into the
// fuel at S, and the products leave it (rho_f/rho_h - 1) S faster along -n.
#include "sim_test_util.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace pyre::sim;
using pyre::sim::test::front_height_m;
using pyre::sim::test::velocity;

namespace {

constexpr double kFrontSpeedTolerance = 0.02;     // issue #4: within 2 %
constexpr double kExpansionTolerance = 0.05;      // issue #4: within 5 %

// A 4 x 64 x 4 column, walls on the sides and floor, open top; still fuel fills
// y < 1 m, products above. No buoyancy or confinement: only the front drives flow.
Scene planar_front_scene(double S, double rho_f, double rho_h) {
    Scene s;
    s.name = "planar front";
    s.cells = {4, 64, 4};
    s.cell_size_m = 1.0 / 32.0;
    s.open_sides = false;
    s.flame_speed_m_per_s = S;
    s.rho_fuel_kg_per_m3 = rho_f;
    s.rho_hot_kg_per_m3 = rho_h;
    s.buoyancy_alpha_m_per_s2_K = 0.0;
    s.vorticity_eps_fuel = 0.0;
    s.vorticity_eps_hot = 0.0;
    s.fps = 24.0;
    s.pressure_tolerance = 1e-6;
    FuelSource slab;
    slab.shape = SourceShape::Box;
    slab.centre_m = {0.0, 0.0, 0.0};
    slab.half_size_m = {10.0, 1.0, 10.0};  // the slab's only face inside the box: y = 1 m
    s.initial_fuel.push_back(slab);
    return s;
}

struct FrontMeasurement {
    double front_speed_rel_fuel_m_per_s;  // S measured: v_fuel - dy_front/dt (n = -y)
    double fuel_v_m_per_s;
    double products_v_m_per_s;
};

FrontMeasurement measure(const Scene& scene, int settle_frames, int frames) {
    FireSolver solver(scene);
    for (int f = 0; f < settle_frames; ++f) solver.advance_frame();
    const double y0 = front_height_m(solver, 2, 2).value();
    const double t0 = solver.time_s();
    for (int f = 0; f < frames; ++f) solver.advance_frame();
    const double y1 = front_height_m(solver, 2, 2).value();
    const double t1 = solver.time_s();
    const double h = scene.cell_size_m;
    const int j_front = int(y1 / h);
    FrontMeasurement m;
    m.fuel_v_m_per_s = velocity(solver, 2, j_front - 4, 2).y();
    m.products_v_m_per_s = velocity(solver, 2, j_front + 8, 2).y();
    m.front_speed_rel_fuel_m_per_s = m.fuel_v_m_per_s - (y1 - y0) / (t1 - t0);
    return m;
}

}  // namespace

TEST_CASE("a planar front burns into still fuel at the flame speed S", "[sim][front]") {
    const double S = 0.5;
    const FrontMeasurement m = measure(planar_front_scene(S, 1.0, 0.5), 2, 10);
    INFO("measured front speed relative to the fuel " << m.front_speed_rel_fuel_m_per_s << " m/s");
    CHECK(std::fabs(m.fuel_v_m_per_s) < 1e-3 * S);
    CHECK(m.front_speed_rel_fuel_m_per_s == Approx(S).epsilon(kFrontSpeedTolerance));
}

TEST_CASE("products leave the front (rho_f/rho_h - 1) S faster than the fuel, along -n", "[sim][front]") {
    const double S = 0.5;
    for (double rho_h : {0.5, 0.2}) {
        const double K = 1.0 / rho_h - 1.0;
        const FrontMeasurement m = measure(planar_front_scene(S, 1.0, rho_h), 2, 10);
        INFO("rho_h " << rho_h << ": products " << m.products_v_m_per_s << " m/s, fuel " << m.fuel_v_m_per_s
                      << " m/s, expected difference " << K * S);
        // n points down (into the fuel): -n is up, so the products move up.
        CHECK(m.products_v_m_per_s - m.fuel_v_m_per_s == Approx(K * S).epsilon(kExpansionTolerance));
        CHECK(m.front_speed_rel_fuel_m_per_s == Approx(S).epsilon(kFrontSpeedTolerance));
    }
}

TEST_CASE("S = 0 or rho_f = rho_h reduces the two gases to plain incompressible smoke", "[sim][front]") {
    SECTION("S = 0: the front is a material surface and nothing expands") {
        FireSolver solver(planar_front_scene(0.0, 1.0, 0.2));
        const double y0 = front_height_m(solver, 2, 2).value();
        for (int f = 0; f < 6; ++f) solver.advance_frame();
        const double y1 = front_height_m(solver, 2, 2).value();
        CHECK(std::fabs(y1 - y0) < 1e-4);
        for (int j = 0; j < 64; j += 7) CHECK(std::fabs(velocity(solver, 2, j, 2).y()) < 1e-6f);
    }
    SECTION("rho_f = rho_h: the front still burns at S but the gas does not move") {
        const double S = 0.5;
        const FrontMeasurement m = measure(planar_front_scene(S, 1.0, 1.0), 2, 10);
        CHECK(std::fabs(m.products_v_m_per_s) < 1e-6);
        CHECK(std::fabs(m.fuel_v_m_per_s) < 1e-6);
        CHECK(m.front_speed_rel_fuel_m_per_s == Approx(S).epsilon(kFrontSpeedTolerance));
    }
}
