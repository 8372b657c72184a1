// The marcher's stages one at a time (render/march_kernel.hpp): the step lattice, one
// step's transfer, and the channel kernels (the SSE one against the scalar one, bit
// for bit).
#include "render/march_kernel.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <random>

using namespace pyre;
using namespace pyre::detail;

TEST_CASE("the step lattice tiles the chord with jittered steps of the step length", "[render][march]") {
    for (const double u : {1.0, 0.25, 0.7}) {
        const StepLattice steps(0.3, 1.45, 0.1, u);
        INFO("jitter " << u << ", " << steps.count << " steps");
        CHECK(steps.begin(0) == 0.3);
        CHECK(steps.end(steps.count - 1) == Approx(1.45).margin(1e-12));
        CHECK(steps.end(0) == Approx(0.3 + u * 0.1).margin(1e-12));
        for (long k = 0; k + 1 < steps.count; ++k) CHECK(steps.end(k) == Approx(steps.begin(k + 1)).margin(1e-12));
        for (long k = 1; k + 1 < steps.count; ++k) CHECK(steps.end(k) - steps.begin(k) == Approx(0.1).margin(1e-12));
        CHECK(steps.end(steps.count - 1) > steps.begin(steps.count - 1));  // no empty last step
        // The steps overlapping a sub-interval cover it and no more.
        const long k0 = steps.first_overlapping(0.62), k1 = steps.last_overlapping(0.91);
        CHECK(steps.begin(k0) <= 0.62);
        CHECK(steps.end(k0) > 0.62);
        CHECK(steps.begin(k1) < 0.91);
        CHECK(steps.end(k1) >= 0.91);
    }
}

TEST_CASE("one step's transfer is e^-x - 1 and (1 - e^-x)/sigma_a, or the step length for Eq. 5", "[render][march]") {
    const float ell = 0.02f;
    for (const float sigma_a : {0.0f, 1e-3f, 0.5f, 2.4f, 2.6f, 40.0f, 500.0f}) {
        const double x = double(sigma_a) * double(ell);
        const StepTransfer exact = step_transfer(sigma_a, ell, true);
        const StepTransfer eq5 = step_transfer(sigma_a, ell, false);
        INFO("sigma_a " << sigma_a << " /m, x = " << x);
        CHECK(double(exact.m) == Approx(std::expm1(-x)).margin(1e-7));
        const double w = x > 0.0 ? -std::expm1(-x) / double(sigma_a) : double(ell);
        CHECK(double(exact.w) == Approx(w).epsilon(1e-6));
        CHECK(eq5.m == exact.m);
        CHECK(eq5.w == ell);
    }
}

TEST_CASE("the SSE channel kernel gives the scalar kernel's bits", "[render][march]") {
    DenseLattice lat;
    lat.nx = 7;
    lat.ny = 5;
    lat.nz = 6;
    lat.channel_count = 4;
    lat.voxel_size_m = 0.05;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> value(0.0f, 30.0f);
    lat.data.resize(std::size_t(lat.nx) * lat.ny * lat.nz * 4);
    for (std::size_t i = 0; i < lat.data.size(); ++i) lat.data[i] = value(rng);
    const DenseCorners corners(lat);
    ChannelKernel<4> fast(corners, 4);
    ScalarChannels<4> fixed(corners, 4);
    ScalarChannels<0> any(corners, 4);
    std::uniform_real_distribution<float> q(-0.5f, 6.5f), tw(0.0f, 0.03f);
    const float wall[3] = {0.25f, 1.5f, 3.0f};
    for (const bool front : {true, false}) {
        fast.start(front ? nullptr : wall);
        fixed.start(front ? nullptr : wall);
        any.start(front ? nullptr : wall);
        for (int n = 0; n < 500; ++n) {
            const float qx = q(rng), qy = q(rng) * 0.6f, qz = q(rng) * 0.8f;
            const float s = fast.fetch(qx, qy, qz);
            CHECK(s == fixed.fetch(qx, qy, qz));
            CHECK(s == any.fetch(qx, qy, qz));
            const StepTransfer st = step_transfer(s, 0.01f, true);
            const double t = tw(rng);
            if (front) {
                fast.add_front(t);
                fixed.add_front(t);
                any.add_front(t);
            } else {
                fast.add_back(double(st.m), double(st.w));
                fixed.add_back(double(st.m), double(st.w));
                any.add_back(double(st.m), double(st.w));
            }
        }
        if (front) {
            fast.finish_front();
            fixed.finish_front();
            any.finish_front();
        }
        for (int c = 0; c < 3; ++c) {
            INFO((front ? "front to back" : "back to front") << ", channel " << c);
            CHECK(fast.sum(c) == fixed.sum(c));
            CHECK(fast.sum(c) == any.sum(c));
            CHECK(fast.sum(c) > 0.0);
        }
    }
}
