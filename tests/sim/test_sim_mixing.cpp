// Sub-grid mixing (sim/mixing.hpp): the explicit diffusion step against the heat
// equation's exact moments, conservation, the maximum principle, and the box it works
// on against the whole domain.
#include "sim/mixing.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace pyre::sim;

namespace {

constexpr float kH = 1.0f / 64.0f;

Field3 field(Dims d, float value = 0.0f) { return Field3(d, kH, Vec3f{0.5f, 0.5f, 0.5f}, value); }

double total(const Field3& q) {
    double s = 0.0;
    for (float v : q.data()) s += double(v);
    return s;
}

// The same step over every cell, without the box: the reference for the box's result.
void mix_everywhere(Field3& q, float lambda, int passes) {
    const Dims d = q.dims();
    for (int pass = 0; pass < passes; ++pass) {
        const Field3 p = q;
        const auto at = [&](int i, int j, int k) {
            return p(std::clamp(i, 0, d.nx - 1), std::clamp(j, 0, d.ny - 1), std::clamp(k, 0, d.nz - 1));
        };
        for (int k = 0; k < d.nz; ++k)
            for (int j = 0; j < d.ny; ++j)
                for (int i = 0; i < d.nx; ++i) {
                    const float sum = at(i - 1, j, k) + at(i + 1, j, k) + at(i, j - 1, k) + at(i, j + 1, k) +
                                      at(i, j, k - 1) + at(i, j, k + 1);
                    q(i, j, k) = p(i, j, k) + lambda * (sum - 6.0f * p(i, j, k));
                }
    }
}

}  // namespace

TEST_CASE("mixing spreads a Gaussian by the heat equation's 2 kappa t", "[sim][mixing]") {
    // A profile along x only: its variance grows by exactly 2 kappa t under the discrete
    // Laplacian (away from the faces), whatever the number of passes.
    const Dims d{160, 3, 3};
    Field3 q = field(d);
    const double sigma_m = 6.0 * kH, centre_m = 80.0 * kH;
    for (int k = 0; k < d.nz; ++k)
        for (int j = 0; j < d.ny; ++j)
            for (int i = 0; i < d.nx; ++i) {
                const double x = (i + 0.5) * kH - centre_m;
                q(i, j, k) = float(std::exp(-x * x / (2.0 * sigma_m * sigma_m)));
            }
    const auto variance = [&](const Field3& f) {
        double m0 = 0.0, m2 = 0.0;
        for (int i = 0; i < d.nx; ++i) {
            const double x = (i + 0.5) * kH - centre_m;
            m0 += f(i, 1, 1);
            m2 += f(i, 1, 1) * x * x;
        }
        return m2 / m0;
    };
    const double before = variance(q), mass = total(q);
    const float kappa = 0.0075f, dt_s = 0.05f;  // kappa dt / h^2 = 1.536: 10 passes
    MixingWorkspace ws;
    mix_scalars({{&q, 0.0f, 0.0f}}, kappa, dt_s, ws);
    const double grown = variance(q) - before, expected = 2.0 * double(kappa) * double(dt_s);
    INFO("variance grew by " << grown << " m^2, 2 kappa t = " << expected);
    CHECK(std::fabs(grown - expected) < 1e-3 * expected);
    CHECK(std::fabs(total(q) - mass) < 1e-5 * mass);  // no flux through the faces
    // The peak falls as sigma / sqrt(sigma^2 + 2 kappa t) (the continuous solution; the
    // grid's 6-cell sigma resolves it to well under 1 %).
    const double peak = *std::max_element(q.data().begin(), q.data().end());
    const double peak_exact = sigma_m / std::sqrt(sigma_m * sigma_m + expected);
    CHECK(std::fabs(peak - peak_exact) < 0.01 * peak_exact);
}

TEST_CASE("mixing conserves, keeps within the initial range and matches the whole-domain step", "[sim][mixing]") {
    const Dims d{24, 20, 16};
    Field3 T = field(d, 300.0f), soot = field(d, 0.0f);
    // A hot, sooty block touching the floor (the domain's face): heat must not leak
    // through it.
    for (int k = 5; k < 11; ++k)
        for (int j = 0; j < 7; ++j)
            for (int i = 8; i < 15; ++i) {
                T(i, j, k) = 1800.0f + 20.0f * float(i - j);
                soot(i, j, k) = 0.1f * float(k - 4);
            }
    Field3 T_ref = T, soot_ref = soot;
    const double heat = total(T) - 300.0 * double(d.count()), soot_mass = total(soot);
    const float kappa = 0.01f, dt_s = 0.02f;  // kappa dt / h^2 = 0.82: 5 passes of 0.164
    MixingWorkspace ws;
    mix_scalars({{&T, 300.0f, 0.0f}, {&soot, 0.0f, 0.0f}}, kappa, dt_s, ws);
    mix_everywhere(T_ref, kappa * dt_s / (kH * kH) / 5.0f, 5);
    mix_everywhere(soot_ref, kappa * dt_s / (kH * kH) / 5.0f, 5);
    CHECK(T.data() == T_ref.data());  // bitwise: the box leaves out only cells it cannot change
    CHECK(soot.data() == soot_ref.data());
    CHECK(std::fabs(total(T) - 300.0 * double(d.count()) - heat) < 1e-4 * heat);
    CHECK(std::fabs(total(soot) - soot_mass) < 1e-5 * soot_mass);
    const auto [T_lo, T_hi] = std::minmax_element(T.data().begin(), T.data().end());
    CHECK(*T_lo >= 300.0f);
    CHECK(*T_hi <= 1800.0f + 20.0f * 14.0f);
    CHECK(*std::min_element(soot.data().begin(), soot.data().end()) >= 0.0f);
    // It mixed: the block's corner cooled, the air beside it warmed.
    CHECK(T(14, 0, 5) < 1800.0f + 20.0f * 14.0f - 100.0f);
    CHECK(T(16, 0, 7) > 310.0f);
}

TEST_CASE("mixing with kappa 0 changes nothing, and negligible values become ambient", "[sim][mixing]") {
    const Dims d{32, 8, 8};
    Field3 soot = field(d, 0.0f);
    soot(2, 4, 4) = 1.0f;
    const Field3 before = soot;
    MixingWorkspace ws;
    mix_scalars({{&soot, 0.0f, 1e-6f}}, 0.0f, 0.05f, ws);
    CHECK(soot.data() == before.data());
    // Long enough to spread across the box: without the floor, every cell would hold a
    // (tiny, eventually denormal) value; with it the far cells stay exactly ambient.
    for (int step = 0; step < 40; ++step) mix_scalars({{&soot, 0.0f, 1e-6f}}, 0.01f, 0.02f, ws);
    CHECK(soot(31, 4, 4) == 0.0f);
    CHECK(soot(3, 4, 4) > 1e-4f);
    for (float v : soot.data()) CHECK((v == 0.0f || v >= 1e-6f));
}
