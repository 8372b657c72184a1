// Velocity advection (sim/advection.hpp): a transverse sine wave carried by a uniform
// stream, whose exact solution is the wave translated, against the first-order trace and
// MacCormack's correction.
#include "sim/advection.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace pyre::sim;

namespace {

constexpr float kPi = 3.14159265358979f;

// u = (U, a sin(2 pi x / L), 0): v depends on x alone, so u . grad v = U dv/dx and the
// exact solution is v(x - U t); u itself stays U.
struct Wave {
    float U_m_per_s = 1.0f, a_m_per_s = 0.1f, L_m = 0.25f;
    float v(float x_m) const { return a_m_per_s * std::sin(2.0f * kPi * x_m / L_m); }
};

struct Run {
    double max_error = 0.0, amplitude = 0.0, exact_amplitude = 0.0;  // of v, over the interior columns
};

Run carry(const Wave& w, bool maccormack, int steps, float dt_s) {
    const Dims cells{64, 8, 8};
    const float dx = 1.0f / 64.0f;
    MacGrid u(cells, dx);
    u.component(0).fill(w.U_m_per_s);
    Field3& v = u.component(1);
    for (int k = 0; k < cells.nz; ++k)
        for (int j = 0; j <= cells.ny; ++j)
            for (int i = 0; i < cells.nx; ++i) v(i, j, k) = w.v((float(i) + 0.5f) * dx);
    FacePhases faces;  // every face in the hot gas, nowhere near a front
    for (int a = 0; a < 3; ++a) {
        faces.fuel[a].assign(face_dims(cells, a).count(), 0);
        faces.g_m_per_s[a].assign(face_dims(cells, a).count(), 0.0f);
    }
    const Field3 phi(cells, dx, Vec3f{0.5f, 0.5f, 0.5f}, -1.0f);
    MacGrid forward, next;
    for (int s = 0; s < steps; ++s) {
        if (maccormack) advect_velocity_maccormack(u, u, faces, phi, dt_s, forward, next);
        else advect_velocity(u, u, faces, dt_s, next);
        std::swap(u, next);
    }
    // Columns the inflow face's clamped samples cannot have reached (U t plus a margin)
    // and away from the outflow face.
    const float t_s = float(steps) * dt_s;
    Run r;
    const int first = int(std::ceil(w.U_m_per_s * t_s / dx)) + 6, last = cells.nx - 6;
    REQUIRE(first + 16 < last);
    for (int i = first; i < last; ++i) {
        const float got = u.component(1)(i, 4, 4);
        const float exact = w.v((float(i) + 0.5f) * dx - w.U_m_per_s * t_s);
        r.max_error = std::max(r.max_error, double(std::fabs(got - exact)));
        r.amplitude = std::max(r.amplitude, double(std::fabs(got)));
        r.exact_amplitude = std::max(r.exact_amplitude, double(std::fabs(exact)));
    }
    CHECK(std::fabs(u.component(0)(32, 4, 4) - w.U_m_per_s) < 1e-6f);
    return r;
}

}  // namespace

TEST_CASE("MacCormack velocity advection carries a wave with far less numerical diffusion", "[sim][advection]") {
    const Wave w;  // 16 cells a wavelength
    // A quarter wavelength (4 cells) of travel at 0.4 cells a step: 10 steps.
    const float dt = 0.4f / 64.0f / w.U_m_per_s;
    const Run sl = carry(w, false, 10, dt), mc = carry(w, true, 10, dt);
    // The first-order trace damps a Fourier mode by |1 - c + c e^{-ik dx}| per step
    // (c = 0.4, k dx = 2 pi / 16): 0.9700 a step, 0.738 after 10 steps.
    const double c = 0.4, theta = 2.0 * 3.14159265358979 / 16.0;
    const double gain = std::pow(std::sqrt(std::pow(1.0 - c + c * std::cos(theta), 2) + std::pow(c * std::sin(theta), 2)), 10);
    CHECK(sl.amplitude == Approx(gain * sl.exact_amplitude).epsilon(0.01));
    // MacCormack loses a few per cent at the crests, where its limiter clamps the
    // correction to the departure cell's values, and its error is under a quarter of the
    // trace's.
    CHECK(mc.amplitude > 0.96 * mc.exact_amplitude);
    CHECK(mc.amplitude <= mc.exact_amplitude * 1.0001);
    CHECK(mc.max_error < 0.25 * sl.max_error);
}
