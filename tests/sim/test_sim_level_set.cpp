// The blue core's level set: reinitialisation to a signed distance, and motion at
// the flame speed for a curved front.
#include "sim/ghost_fluid.hpp"
#include "sim/level_set.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace pyre::sim;

namespace {

// First-order fast sweeping on a sphere of R = 9.6 cells: errors O(h / R) ~ 0.1.
constexpr double kGradientMeanTolerance = 0.05;  // mean ||grad phi| - 1| in the band
constexpr double kGradientMaxTolerance = 0.15;   // worst cell
constexpr double kZeroSetShiftCells = 0.05;      // interface displacement by reinitialisation

// A sphere of fuel, phi = g(x) (R - r): the right zero set, far from a distance.
Field3 distorted_sphere(Dims n, float h, double R) {
    Field3 phi(n, h, {0.5f, 0.5f, 0.5f});
    for (int k = 0; k < n.nz; ++k)
        for (int j = 0; j < n.ny; ++j)
            for (int i = 0; i < n.nx; ++i) {
                const double x = (i + 0.5) * double(h) - 0.5, y = (j + 0.5) * double(h) - 0.5, z = (k + 0.5) * double(h) - 0.5;
                const double r = std::sqrt(x * x + y * y + z * z);
                phi(i, j, k) = float((R - r) * (1.0 + 1.5 * (x + 0.5)) * (0.6 + y * y * 4.0));
            }
    return phi;
}

// Radius of the zero set along +x through the centre (linear interpolation).
double radius_along_x(const Field3& phi, float h) {
    const Dims n = phi.dims();
    const int j = n.ny / 2, k = n.nz / 2;
    for (int i = n.nx / 2; i + 1 < n.nx; ++i) {
        const float a = phi(i, j, k), b = phi(i + 1, j, k);
        if (a > 0.0f && b <= 0.0f) {
            const double t = double(a) / double(a - b);
            // cell centres at (i + 0.5) h; the centre of the box is between cells.
            return (i + 0.5 + t) * double(h) - 0.5;
        }
    }
    return -1.0;
}

}  // namespace

TEST_CASE("reinitialisation keeps |grad phi| = 1 in the band and the front in place", "[sim][level_set]") {
    const Dims n{32, 32, 32};
    const float h = 1.0f / 32.0f;
    const double R = 0.3;
    Field3 phi = distorted_sphere(n, h, R);
    const double r_before = radius_along_x(phi, h);
    const float band = 6.0f * h;
    reinitialise(phi, band);
    const double r_after = radius_along_x(phi, h);
    CHECK(std::fabs(r_after - r_before) < kZeroSetShiftCells * double(h));

    double sum = 0, worst = 0;
    int count = 0;
    double worst_distance_error = 0;
    for (int k = 1; k < n.nz - 1; ++k)
        for (int j = 1; j < n.ny - 1; ++j)
            for (int i = 1; i < n.nx - 1; ++i) {
                const float p = phi(i, j, k);
                // Inside the band, one cell clear of its clamped edge.
                if (std::fabs(p) > band - 1.5f * h) continue;
                const float gx = phi.centred_derivative(i, j, k, 0), gy = phi.centred_derivative(i, j, k, 1),
                            gz = phi.centred_derivative(i, j, k, 2);
                const double g = std::sqrt(double(gx * gx + gy * gy + gz * gz));
                sum += std::fabs(g - 1.0);
                worst = std::max(worst, std::fabs(g - 1.0));
                ++count;
                const double x = (i + 0.5) * double(h) - 0.5, y = (j + 0.5) * double(h) - 0.5, z = (k + 0.5) * double(h) - 0.5;
                const double exact = R - std::sqrt(x * x + y * y + z * z);
                worst_distance_error = std::max(worst_distance_error, std::fabs(double(p) - exact));
            }
    INFO("cells " << count << ", mean ||grad phi| - 1| " << sum / count << ", worst " << worst
                  << ", worst distance error " << worst_distance_error / double(h) << " cells");
    REQUIRE(count > 1000);
    CHECK(sum / count < kGradientMeanTolerance);
    CHECK(worst < kGradientMaxTolerance);
    CHECK(worst_distance_error < 0.5 * double(h));
}

TEST_CASE("a sphere of still fuel burns inwards at the flame speed", "[sim][level_set]") {
    const Dims n{32, 32, 32};
    const float h = 1.0f / 32.0f;
    const double R = 0.3, S = 0.5;
    Field3 phi = distorted_sphere(n, h, R);
    reinitialise(phi, 6.0f * h);
    MacGrid still(n, h);  // u_f = 0
    const float dt = 0.4f * h / float(S);
    const int steps = 10;
    Field3 next;
    LevelSetAdvectionWorkspace workspace;
    for (int s = 0; s < steps; ++s) {
        NormalField normals;
        level_set_normals(phi, 6.0f * h, normals);
        advect_level_set(phi, normals, still, float(S), dt, 6.0f * h, next, workspace);
        reinitialise(next, 6.0f * h);
        std::swap(phi, next);
    }
    const double expected = R - S * double(dt) * steps;
    CHECK(radius_along_x(phi, h) == Approx(expected).epsilon(0.02));
}
