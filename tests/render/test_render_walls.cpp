// Walls lit by the fire: the exact sum's cosθ/r² law, the mean-point approximation's
// error bound on a symmetric case, and the tree method against the exact sum.
#include "pyre/core/constants.hpp"
#include "pyre/render/marcher.hpp"
#include "pyre/render/render.hpp"
#include "pyre/render/walls.hpp"
#include "support/render_fixtures.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace pyre;
using test::Voxel;

namespace {
constexpr double h = 0.1;  // voxel size (m)

// An empty 21³ box (voxel centres 0..2 m) with the given emitting voxels.
GridMedium box_with(const std::vector<std::array<int, 3>>& hot, float e) {
    return test::rgb_medium(21, 21, 21, h, Vec3(0, 0, 0), [&](int x, int y, int z) {
        for (const auto& c : hot)
            if (c[0] == x && c[1] == y && c[2] == z) return Voxel{0.0f, e, 0.5f * e, 0.25f * e};
        return Voxel{0.0f, 0.0f, 0.0f, 0.0f};
    });
}
}  // namespace

TEST_CASE("exact walls: a hot voxel's irradiance falls off as cos(theta)/r^2", "[render][walls]") {
    const float e = 50.0f;
    const GridMedium m = box_with({{10, 15, 10}}, e);  // source at (1, 1.5, 1)
    WallSettings ws;
    ws.method = WallMethod::Exact;
    const WallLighting walls(m, ws);
    REQUIRE(walls.emitter_count() == 1);
    const double I = double(e) * h * h * h;  // intensity e·V (W/sr per unit emission)
    const double floor_y = m.bounds().lo.y;
    const Vec3 src(1.0, 1.5, 1.0);
    for (double x : {1.0, 1.3, 1.8, 2.0}) {
        const Vec3 p(x, floor_y, 0.7);
        const Vec3 d = src - p;
        const double r = length(d), cos_theta = d.y / r;
        float E[3];
        walls.irradiance(BoxFace::YLow, p, E);
        CHECK(E[0] == Approx(I * cos_theta / (r * r)).epsilon(1e-5));
        CHECK(E[1] == Approx(0.5 * I * cos_theta / (r * r)).epsilon(1e-5));
    }
    // Radiance is albedo·E/π; the ceiling (off by default) stays dark in renders.
    float E[3], L[3];
    walls.irradiance(BoxFace::YLow, Vec3(1.2, floor_y, 1.1), E);
    walls.radiance(BoxFace::YLow, Vec3(1.2, floor_y, 1.1), L);
    CHECK(L[0] == Approx(0.5 * double(E[0]) / constants::pi));
    CHECK_FALSE(walls.enabled(BoxFace::YHigh));
    CHECK(walls.enabled(BoxFace::YLow));

    // A ray through empty space that ends on the floor sees exactly that radiance.
    MarchSettings ms;
    ms.step_m = 0.05;
    const Marcher marcher(m, ms, &walls);
    const Vec3 target(0.4, floor_y, 0.5);
    const Vec3 eye(0.4, 1.0, 3.0);
    const Ray ray{eye, normalize(target - eye)};
    float L_ray[3], L_wall[3];
    const MarchResult r = marcher.integrate(ray, 0.0, 1e9, L_ray);
    REQUIRE(r.box.exit_face == BoxFace::YLow);
    walls.radiance(BoxFace::YLow, ray.at(r.box.t_exit), L_wall);
    CHECK(L_ray[0] == Approx(L_wall[0]).epsilon(1e-5));
    CHECK(L_ray[0] > 0.0f);
}

TEST_CASE("mean-point walls: error bounded on a symmetric pair", "[render][walls]") {
    // Two equal sources at x = 1 ± a above the floor point (1, floor, 1): exact
    // E = 2I·d/(a² + d²)^{3/2}, mean point E = 2I/d²; with x = (a/d)² the relative error
    // is (1 + x)^{3/2} − 1, between 1.5·x and 1.5·x·(1 + x)^{1/2} (mean value theorem).
    const float e = 10.0f;
    for (int a_vox : {1, 3, 5}) {
        const GridMedium m = box_with({{10 - a_vox, 12, 10}, {10 + a_vox, 12, 10}}, e);
        WallSettings exact_ws, mean_ws;
        exact_ws.method = WallMethod::Exact;
        mean_ws.method = WallMethod::MeanPoint;
        const WallLighting exact(m, exact_ws), mean(m, mean_ws);
        const Vec3 p(1.0, m.bounds().lo.y, 1.0);
        float Ee[3], Em[3];
        exact.irradiance(BoxFace::YLow, p, Ee);
        mean.irradiance(BoxFace::YLow, p, Em);
        const double a = a_vox * h, d = 1.2 - p.y;
        const double I = double(e) * h * h * h;
        CHECK(Ee[0] == Approx(2 * I * d / std::pow(a * a + d * d, 1.5)).epsilon(1e-5));
        CHECK(Em[0] == Approx(2 * I / (d * d)).epsilon(1e-5));
        const double err = std::abs(double(Em[0]) - double(Ee[0])) / double(Ee[0]);
        const double x = (a / d) * (a / d);
        CHECK(err == Approx(std::pow(1.0 + x, 1.5) - 1.0).epsilon(1e-4));
        CHECK(err <= 1.5 * x * std::sqrt(1.0 + x));
        CHECK(err >= 1.5 * x);
    }
}

TEST_CASE("tree walls match the exact sum within the opening-angle error", "[render][walls]") {
    // A lumpy emitter filling part of the box.
    const GridMedium m = test::rgb_medium(24, 24, 24, 0.05, Vec3(0, 0, 0), [](int x, int y, int z) {
        const double r2 = ((x - 12) * (x - 12) + (y - 8) * (y - 8) + (z - 12) * (z - 12)) / 49.0;
        const double g = r2 < 1.0 ? (1.0 - r2) * (1.2 + std::sin(0.8 * x + 0.3 * z)) : 0.0;
        return Voxel{1.0f, float(g), float(0.5 * g), float(0.1 * g)};
    });
    WallSettings exact_ws, tree_ws, mean_ws;
    exact_ws.method = WallMethod::Exact;
    tree_ws.method = WallMethod::Tree;
    tree_ws.tree_opening = 0.25;
    mean_ws.method = WallMethod::MeanPoint;
    const WallLighting exact(m, exact_ws), tree(m, tree_ws), mean(m, mean_ws);
    double worst_tree = 0.0, worst_mean = 0.0;
    const Box& b = m.bounds();
    for (BoxFace f : {BoxFace::YLow, BoxFace::XLow, BoxFace::ZHigh})
        for (int i = 0; i < 9; ++i)
            for (int j = 0; j < 9; ++j) {
                Vec3 p = b.lo + Vec3((i + 0.5) / 9 * b.extent().x, (j + 0.5) / 9 * b.extent().y,
                                     (j + 0.5) / 9 * b.extent().z);
                const int axis = face_axis(f);
                p[axis] = face_is_high(f) ? b.hi[axis] : b.lo[axis];
                if (f == BoxFace::YLow) p.z = b.lo.z + (i * 7 % 9 + 0.5) / 9 * b.extent().z;
                float Ee[3], Et[3], Em[3];
                exact.irradiance(f, p, Ee);
                tree.irradiance(f, p, Et);
                mean.irradiance(f, p, Em);
                REQUIRE(Ee[0] > 0.0f);
                worst_tree = std::max(worst_tree, std::abs(double(Et[0]) - double(Ee[0])) / double(Ee[0]));
                worst_mean = std::max(worst_mean, std::abs(double(Em[0]) - double(Ee[0])) / double(Ee[0]));
            }
    INFO("worst relative error: tree " << worst_tree << ", mean point " << worst_mean);
    CHECK(worst_tree < 0.01);
    CHECK(worst_tree < 0.2 * worst_mean);
}

TEST_CASE("exact walls with attenuation: Beer-Lambert through an absorbing slab", "[render][walls]") {
    // A hot voxel at (1, 1.5, 1) above a slab of σa = 2/m filling voxel rows y = 5..9:
    // along any line the trilinear σa integrates to 2/m · 0.5 m / cosθ = 1/cosθ.
    const float e = 50.0f, sigma_a = 2.0f;
    const GridMedium m = test::rgb_medium(21, 21, 21, h, Vec3(0, 0, 0), [&](int x, int y, int z) {
        if (x == 10 && y == 15 && z == 10) return Voxel{0.0f, e, e, e};
        if (y >= 5 && y <= 9) return Voxel{sigma_a, 0.0f, 0.0f, 0.0f};
        return Voxel{0.0f, 0.0f, 0.0f, 0.0f};
    });
    WallSettings plain;
    plain.method = WallMethod::Exact;
    WallSettings attenuated = plain;
    attenuated.attenuate = true;
    attenuated.attenuation_step_m = 0.01;
    const WallLighting open(m, plain), shaded(m, attenuated);
    const double floor_y = m.bounds().lo.y;
    const Vec3 src(1.0, 1.5, 1.0);
    for (double x : {1.0, 1.4, 1.9}) {
        const Vec3 p(x, floor_y, 1.0);
        const double cos_theta = (src.y - p.y) / length(src - p);
        float E_open[3], E_shaded[3];
        open.irradiance(BoxFace::YLow, p, E_open);
        shaded.irradiance(BoxFace::YLow, p, E_shaded);
        CHECK(double(E_shaded[0]) / double(E_open[0]) ==
              Approx(std::exp(-1.0 / cos_theta)).epsilon(1e-3));
    }
}
