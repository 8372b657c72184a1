// Whole-solver checks on small burners: buoyancy, the emitting medium, bitwise
// checkpoints (the blue core's shape: test_sim_nozzle.cpp).
#include "pyre/core/error.hpp"
#include "sim/combustion.hpp"
#include "support/sim_test_util.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

using namespace pyre::sim;
using namespace pyre::sim::test;

namespace {

// A round nozzle on the floor, fuel at v_f upwards: 20 x 32 x 20 cells of 1/32 m and
// a radius of 4 cells.
Scene nozzle_scene(double S, double v_f, double rho_h, double alpha) {
    Scene s;
    s.name = "nozzle";
    const int n = 20;
    s.cells = {n, 32, n};
    s.cell_size_m = 1.0 / 32.0;
    s.flame_speed_m_per_s = S;
    s.rho_fuel_kg_per_m3 = 1.0;
    s.rho_hot_kg_per_m3 = rho_h;
    s.buoyancy_alpha_m_per_s2_K = alpha;
    s.vorticity_eps_fuel = 0.0;
    s.vorticity_eps_hot = 0.0;
    s.fps = 24.0;
    s.cfl = 2.0;
    s.pressure_tolerance = 1e-5;
    FuelSource nozzle;
    nozzle.shape = SourceShape::Disc;
    const double h = s.cell_size_m;
    const double axis = n / 2 + 0.5;  // on the axis of cell column n/2
    nozzle.centre_m = {axis * h, 1.5 * h, axis * h};
    nozzle.radius_m = 4.0 * h;
    nozzle.speed_m_per_s = v_f;
    s.sources.push_back(nozzle);
    return s;
}

std::string state_bytes(const FireSolver& solver) {
    std::ostringstream out;
    solver.save_state(out);
    return out.str();
}

}  // namespace

TEST_CASE("buoyancy lifts the hot products", "[sim][fire][buoyancy]") {
    auto centroid_and_lift = [](double alpha) {
        FireSolver solver(nozzle_scene(0.5, 1.0, 1.0, alpha));
        for (int f = 0; f < 6; ++f) solver.advance_frame();
        const auto grids = pyre::frame_grids(solver.output());
        const auto T = float_grid(grids, "temperature");
        const auto vel = vec_grid(grids, "vel")->getConstAccessor();
        const double T_air = solver.scene().T_air_K;
        double w = 0, wy = 0, wv = 0;
        for (auto it = T->cbeginValueOn(); it; ++it) {
            const double excess = double(*it) - T_air;
            const openvdb::Coord c = it.getCoord();
            w += excess;
            wy += excess * (c.y() + 0.5) * solver.scene().cell_size_m;
            wv += excess * double(vel.getValue(c).y());
        }
        return std::make_pair(wy / w, wv / w);
    };
    const Scene scene = nozzle_scene(0.5, 1.0, 1.0, 0.05);
    const auto still = centroid_and_lift(0.0);
    const auto buoyant = centroid_and_lift(scene.buoyancy_alpha_m_per_s2_K);
    INFO("hot-gas centroid " << still.first << " m -> " << buoyant.first << " m; mean rise speed " << still.second
                             << " -> " << buoyant.second << " m/s");
    // 1700 K above ambient at alpha = 0.05 is 85 m/s^2 of lift: the hot gas must be
    // markedly faster, yet no faster than free acceleration at T_max for the whole
    // run allows (the hot gas leaves the 1 m box within it: its centroid says nothing).
    const double t_s = 6.0 / scene.fps;
    CHECK(buoyant.second > still.second + 0.5);
    CHECK(buoyant.second < scene.buoyancy_alpha_m_per_s2_K * (scene.T_max_K - scene.T_air_K) * t_s);
}

TEST_CASE("the medium absorbs and emits wherever the gas is hot", "[sim][fire][medium]") {
    Scene scene = nozzle_scene(0.5, 1.0, 0.2, 0.01);
    scene.soot_yield_per_s = 0.0;  // no soot at all: only the hot-gas term
    FireSolver solver(scene);
    for (int f = 0; f < 4; ++f) solver.advance_frame();
    const auto grids = pyre::frame_grids(solver.output());
    const auto T = float_grid(grids, "temperature");
    const auto density = float_grid(grids, "density");
    REQUIRE(density->metaValue<float>("pyre:sigma_a_per_density") == 1.0f);
    const auto d = density->getConstAccessor();
    const double T_air = scene.T_air_K, T_max = scene.T_max_K;
    int hot = 0, dark = 0;
    float T_lo = 1e30f, T_hi = 0;
    for (auto it = T->cbeginValueOn(); it; ++it) {
        T_lo = std::min(T_lo, *it);
        T_hi = std::max(T_hi, *it);
        const double fraction = (double(*it) - T_air) / (T_max - T_air);
        if (fraction < 0.1) continue;
        ++hot;
        // sigma_a = density * 1/m = sigma_a_hot_gas * (T - T_air)/(T_max - T_air).
        if (std::fabs(double(d.getValue(it.getCoord())) - scene.sigma_a_hot_gas_per_m * fraction) > 1e-4) ++dark;
    }
    CHECK(hot > 100);
    CHECK(dark == 0);
    CHECK(double(T_lo) >= scene.T_air_K);
    CHECK(double(T_hi) <= scene.T_max_K * (1 + 1e-6));
}

// Soot inception: burnt gas makes no soot until soot_inception_time_s after the front,
// read as the distance (rho_f/rho_h) S times that behind it (the default scene's
// soot-free blue base). A planar front across y, products above it at T_max.
TEST_CASE("soot forms only beyond the inception distance behind the front", "[sim][fire][medium]") {
    const float h = 1.0f / 64.0f, front_y_m = 0.1f, dt_s = 0.01f;
    const Dims dims{4, 64, 4};
    Field3 phi(dims, h, Vec3f{0.5f, 0.5f, 0.5f});  // > 0 in the fuel, below the front
    for (int k = 0; k < dims.nz; ++k)
        for (int j = 0; j < dims.ny; ++j)
            for (int i = 0; i < dims.nx; ++i) phi(i, j, k) = front_y_m - (float(j) + 0.5f) * h;
    CombustionModel m;
    m.products_speed_m_per_s = 2.5f;
    m.soot_yield_per_s = 1.0f;
    // Soot made in one step at each height: (distance behind the front, soot).
    auto one_step = [&](float inception_s) {
        m.soot_inception_m = m.products_speed_m_per_s * inception_s;
        Field3 T(dims, h, Vec3f{0.5f, 0.5f, 0.5f}, m.T_max_K), soot(dims, h, Vec3f{0.5f, 0.5f, 0.5f}, 0.0f);
        update_combustion(phi, T, soot, m, dt_s);
        std::vector<std::pair<float, float>> out;
        for (int j = 0; j < dims.ny; ++j) out.emplace_back((float(j) + 0.5f) * h - front_y_m, soot(1, j, 1));
        return out;
    };
    const float inception_m = 2.5f * 0.06f;  // 0.15 m
    int checked_near = 0, checked_far = 0;
    for (const auto& [behind_m, soot] : one_step(0.06f)) {
        INFO("behind the front " << behind_m << " m: soot " << soot);
        if (behind_m < inception_m - 0.5f * h) {
            CHECK(soot == 0.0f);
            checked_near += behind_m > 0.0f;
        } else if (behind_m > inception_m + 0.5f * h) {
            CHECK(soot > 0.9f * dt_s * m.soot_yield_per_s);  // burning gas: flame(T) near 1
            ++checked_far;
        }
    }
    CHECK(checked_near >= 8);
    CHECK(checked_far >= 8);
    // Without the delay the same burnt gas makes soot right behind the front.
    for (const auto& [behind_m, soot] : one_step(0.0f))
        if (behind_m > 0.0f) CHECK(soot > 0.9f * dt_s * m.soot_yield_per_s);
}

TEST_CASE("save_state / load_state continue bitwise, runs repeat bitwise", "[sim][fire][checkpoint]") {
    Scene scene = nozzle_scene(0.4, 1.0, 0.25, 0.02);
    scene.cells = {16, 24, 16};
    scene.sources[0].centre_m = {8.5 / 32, 1.5 / 32, 8.5 / 32};
    scene.vorticity_eps_hot = 1.0;
    scene.scalar_upres = 2;

    FireSolver a(scene);
    for (int f = 0; f < 3; ++f) a.advance_frame();
    const std::string checkpoint = state_bytes(a);
    for (int f = 0; f < 2; ++f) a.advance_frame();

    FireSolver b(scene);
    std::istringstream in(checkpoint);
    b.load_state(in);
    CHECK(b.frames_done() == 3);
    for (int f = 0; f < 2; ++f) b.advance_frame();
    CHECK(b.frames_done() == 5);
    CHECK(b.time_s() == a.time_s());
    CHECK(state_bytes(a) == state_bytes(b));

    FireSolver c(scene);
    for (int f = 0; f < 5; ++f) c.advance_frame();
    CHECK(state_bytes(a) == state_bytes(c));

    std::istringstream garbage("not a checkpoint");
    CHECK_THROWS_AS(b.load_state(garbage), pyre::Error);
}
