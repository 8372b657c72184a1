#pragma once
// The marcher's stages below the ray (marcher.cpp): the step lattice along a chord,
// the transfer of one step, and the per-sample channel work behind one small kernel
// interface, so that the SIMD path is a second implementation of that interface
// rather than `#if` blocks inside the march.
//
// A channel kernel holds the medium's channels at the last sample (σa first, then the
// emission channels) and the radiance sums:
//   start(L_wall)        sums = 0 (front to back, L_wall null) or the wall's radiance
//                        (back to front)
//   fetch(q)             trilinear sample at index-space q; returns σa
//   add_front(T·w)       L += T·w·e   (front to back) ... then finish_front()
//   add_back(m, w)       L += L·m + w·e   (back to front, Nilsson & Kinner Eq. 5)
//   sum(c)               the sums, as doubles
// ScalarChannels<NC> serves every channel count; Sse4Channels (σa, r, g, b in one
// register, the emission sums two at a time in doubles) does the same products and
// sums in the same order, so both give the same bits. Both take the medium's layout as
// a corner finder (medium/trilinear.hpp: DenseCorners, SparseCorners), so the march is
// written once for both layouts.
#include "medium/trilinear.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace pyre::detail {

// Everything here is inlined into the march, so that it is compiled for each of the
// march's instruction sets (marcher.cpp, PYRE_MARCH_CLONES) rather than called at the
// baseline one.
#if defined(__GNUC__)
#define PYRE_MARCH_INLINE [[gnu::always_inline]] inline
#else
#define PYRE_MARCH_INLINE inline
#endif

// The most channels a medium may have (σa plus emission channels).
constexpr int kMaxMarchChannels = 512;

// Step k of the lattice along the chord [ts, te] with jitter u ∈ (0, 1]:
// [ts + max(0, k − 1 + u)·Δx, min(ts + (k + u)·Δx, te)]; only the first and last are short.
struct StepLattice {
    double ts, te, dx, u;
    long count;
    StepLattice(double ts_, double te_, double dx_, double u_) : ts(ts_), te(te_), dx(dx_), u(u_) {
        count = static_cast<long>(std::ceil((te - ts) / dx - u)) + 1;
        if (count < 1) count = 1;
        // Guard against rounding: the last step must start before te.
        while (count > 1 && begin(count - 1) >= te - 1e-9 * dx) --count;
    }
    double begin(long k) const { return k == 0 ? ts : ts + (static_cast<double>(k) - 1.0 + u) * dx; }
    double end(long k) const { return std::min(ts + (static_cast<double>(k) + u) * dx, te); }
    // Steps overlapping [a, b].
    long first_overlapping(double a) const {
        const long k = static_cast<long>(std::floor((a - ts) / dx - u)) + 1;
        return std::clamp(k, 0L, count - 1);
    }
    long last_overlapping(double b) const {
        const long k = static_cast<long>(std::ceil((b - ts) / dx + 1.0 - u)) - 1;
        return std::clamp(k, 0L, count - 1);
    }
};

// One step of length ℓ through constant σa: m = e^{−σa ℓ} − 1 (the transmittance's
// change, T ← T + T·m) and the emission weight w = (1 − e^{−σa ℓ})/σa (exact
// quadrature) or ℓ (Nilsson & Kinner's Eq. 5).
struct StepTransfer {
    float m, w;
};
PYRE_MARCH_INLINE StepTransfer step_transfer(float sigma_a, float ell, bool exact) {
    const float x = sigma_a * ell;
    if (std::fabs(x) < 0.05f) {
        // Series: (1 − e^{−x})/x = 1 − x/2 + x²/6 − x³/24 + O(x⁴/120) = p, so
        // m = −x·p and w = ℓ·p, without cancellation or division (error < 6e-8).
        const float x2 = x * x;
        const float p = (1.0f - 0.5f * x) + x2 * (1.0f / 6.0f - x * (1.0f / 24.0f));
        return {-x * p, exact ? ell * p : ell};
    }
    const float m = std::exp(-x) - 1.0f;
    return {m, exact ? -m / sigma_a : ell};
}

// Any channel count: NC at compile time (fixed arrays the compiler can keep in
// registers), or 0 and the lattice's count at run time.
template <int NC, class Corners = DenseCorners>
class ScalarChannels {
public:
    ScalarChannels(const Corners& corners, int channel_count)
        : corners_(corners), nc_(NC > 0 ? NC : channel_count), ne_(nc_ - 1) {}
    int emission_channels() const { return ne_; }
    PYRE_MARCH_INLINE void start(const float* L_wall) {
        for (int c = 0; c < ne_; ++c) L_[c] = L_wall ? double(L_wall[c]) : 0.0;
    }
    PYRE_MARCH_INLINE float fetch(float qx, float qy, float qz) {
        trilinear_from<NC>(corners_(qx, qy, qz), nc_, v_);
        return v_[0];
    }
    PYRE_MARCH_INLINE void add_front(double tw) {
        for (int c = 0; c < ne_; ++c) L_[c] += tw * double(v_[1 + c]);
    }
    PYRE_MARCH_INLINE void add_back(double m, double w) {
        for (int c = 0; c < ne_; ++c) L_[c] += L_[c] * m + w * double(v_[1 + c]);
    }
    PYRE_MARCH_INLINE void finish_front() {}
    PYRE_MARCH_INLINE double& sum(int c) { return L_[c]; }

private:
    static constexpr int kSize = NC > 0 ? NC : kMaxMarchChannels;
    Corners corners_;
    int nc_, ne_;
    float v_[kSize];
    double L_[kSize];  // accumulators in double: thousands of steps stay accurate to ~1e-12
};

#if defined(__SSE2__)
// Four channels (σa, r, g, b): one register from the fetch to the sums.
template <class Corners = DenseCorners>
class Sse4Channels {
public:
    Sse4Channels(const Corners& corners, int) : corners_(corners) {}
    int emission_channels() const { return 3; }
    PYRE_MARCH_INLINE void start(const float* L_wall) {
        for (int c = 0; c < 3; ++c) L_[c] = L_wall ? double(L_wall[c]) : 0.0;
        L_rg_ = _mm_setzero_pd();
        L_b_ = _mm_setzero_pd();
    }
    PYRE_MARCH_INLINE float fetch(float qx, float qy, float qz) {
        v4_ = trilinear4(corners_(qx, qy, qz));
        return _mm_cvtss_f32(v4_);
    }
    PYRE_MARCH_INLINE void add_front(double tw) {
        // L[c] += tw·v[1 + c]: the same products and sums, two at a time.
        const __m128d t2 = _mm_set1_pd(tw);
        const __m128 rg = _mm_shuffle_ps(v4_, v4_, _MM_SHUFFLE(3, 3, 2, 1));
        const __m128 bb = _mm_shuffle_ps(v4_, v4_, _MM_SHUFFLE(3, 3, 3, 3));
        L_rg_ = _mm_add_pd(L_rg_, _mm_mul_pd(t2, _mm_cvtps_pd(rg)));
        L_b_ = _mm_add_pd(L_b_, _mm_mul_pd(t2, _mm_cvtps_pd(bb)));
    }
    PYRE_MARCH_INLINE void add_back(double m, double w) {
        float v[4];
        _mm_storeu_ps(v, v4_);
        for (int c = 0; c < 3; ++c) L_[c] += L_[c] * m + w * double(v[1 + c]);
    }
    PYRE_MARCH_INLINE void finish_front() {
        _mm_storeu_pd(L_, L_rg_);
        L_[2] = _mm_cvtsd_f64(L_b_);
    }
    PYRE_MARCH_INLINE double& sum(int c) { return L_[c]; }

private:
    Corners corners_;
    __m128 v4_ = _mm_setzero_ps();
    __m128d L_rg_ = _mm_setzero_pd(), L_b_ = _mm_setzero_pd();  // (L[0], L[1]), (L[2], –)
    double L_[3] = {0.0, 0.0, 0.0};
};
#endif

// The kernel the march uses for NC channels.
#if defined(__SSE2__)
template <int NC, class Corners = DenseCorners>
using ChannelKernel = std::conditional_t<NC == 4, Sse4Channels<Corners>, ScalarChannels<NC, Corners>>;
#else
template <int NC, class Corners = DenseCorners>
using ChannelKernel = ScalarChannels<NC, Corners>;
#endif

}  // namespace pyre::detail
