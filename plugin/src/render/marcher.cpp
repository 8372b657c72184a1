#include "pyre/render/marcher.hpp"

#include "pyre/core/error.hpp"
#include "pyre/core/invalid_parameter.hpp"
#include "pyre/render/walls.hpp"
#include "medium/trilinear.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace pyre {

namespace {

// "0.001 m", "1e-09 m": a length as the user wrote it, not std::to_string's six decimals.
std::string metres(double length_m) {
    char text[32];
    std::snprintf(text, sizeof text, "%g m", length_m);
    return text;
}

constexpr int max_channels = 512;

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

// On x86-64 Linux with GCC the march is compiled twice, for the baseline instruction set
// and for x86-64-v3 (AVX2, FMA), and the dynamic loader picks the one the machine runs
// (an ifunc): about 15 % faster where AVX2 is there. The two differ in the last bits of
// a result (the second contracts a·b + c into one rounding).
#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__) && !defined(__clang__)
#define PYRE_MARCH_CLONES __attribute__((target_clones("default", "arch=x86-64-v3")))
#else
#define PYRE_MARCH_CLONES
#endif

template <int NC>
PYRE_MARCH_CLONES
MarchResult march(const GridMedium& medium, const MarchSettings& s, const WallLighting* walls,
                  const Ray& ray, double t0, double t1, float* L_out, double jitter) {
    const DenseLattice& lat = medium.lattice();
    const int nc = NC > 0 ? NC : lat.channel_count;
    const int ne = NC > 0 ? NC - 1 : nc - 1;
    MarchResult result;
    for (int c = 0; c < ne; ++c) L_out[c] = 0.0f;
    const BoxHit hit = intersect(ray, medium.bounds(), t0, t1);
    result.box = hit;
    const double sigma_amb = s.ambient_sigma_a_per_m;
    // Energy lost between the near plane (t0) and t.
    const auto ambient_to = [&](double t) {
        return sigma_amb > 0.0 ? static_cast<float>(std::exp(-sigma_amb * (t - t0))) : 1.0f;
    };

    // The wall the ray ends on: where it leaves the room (which holds the medium's box).
    float L_wall[max_channels];
    bool has_wall = false;
    BoxHit room_hit;
    if (walls) {
        room_hit = intersect(ray, walls->room().box, t0, t1);
        has_wall = room_hit.hit && room_hit.leaves_box && walls->enabled(room_hit.exit_face);
        if (has_wall) walls->radiance(room_hit.exit_face, ray.at(room_hit.t_exit), L_wall);
    }
    if (!hit.hit) {
        // Only the ambient medium: its transmittance over the whole segment, and the
        // wall seen through it up to the room's entry.
        result.transmittance = ambient_to(t1);
        if (has_wall) {
            const float T_room = ambient_to(room_hit.t_enter);
            for (int c = 0; c < ne; ++c) L_out[c] = L_wall[c] * T_room;
        }
        return result;
    }
    result.hit_box = true;
    // Energy lost between the near plane (t0) and the box entry.
    const float T_ambient = ambient_to(hit.t_enter);

    thread_local std::vector<RayExtent> extents;
    if (s.skip_empty && !medium.bricks().none_empty) {
        medium.ray_extents(ray, hit.t_enter, hit.t_exit, extents);
    } else {
        extents.assign(1, RayExtent{hit.t_enter, hit.t_exit, 0.0f});
    }

    const StepLattice steps(hit.t_enter, hit.t_exit, s.step_m, jitter);
    const detail::LatticeFrame frame(lat);
    const float* data = lat.data.data();
    const double inv_h = 1.0 / lat.voxel_size_m;
    // Index-space position at the chord start and per metre of t.
    const Vec3 p_enter = ray.at(hit.t_enter);
    const float q0x = static_cast<float>((p_enter.x - lat.world_origin.x) * inv_h);
    const float q0y = static_cast<float>((p_enter.y - lat.world_origin.y) * inv_h);
    const float q0z = static_cast<float>((p_enter.z - lat.world_origin.z) * inv_h);
    const float dqx = static_cast<float>(ray.direction.x * inv_h);
    const float dqy = static_cast<float>(ray.direction.y * inv_h);
    const float dqz = static_cast<float>(ray.direction.z * inv_h);
    const bool exact = s.quadrature == Quadrature::Exact;

    // Fixed-size arrays when the channel count is known let them live in registers.
    constexpr int v_size = NC > 0 ? NC : max_channels;
    float v[v_size];
#if defined(__SSE2__)
    // Four channels (σa, r, g, b) stay in one register from the fetch to the sums.
    constexpr bool simd4 = NC == 4;
    __m128 v4 = _mm_setzero_ps();
#else
    constexpr bool simd4 = false;
#endif
    // Full interior steps (1 <= k < count − 1) have length Δx and midpoints at
    // (k − ½ + u)·Δx from the chord start; the first and last steps are computed in full.
    const float dx_f = static_cast<float>(s.step_m);
    const float mid_offset = static_cast<float>(jitter - 0.5);
    const long last = steps.count - 1;
    // One step: sample at the midpoint, return m = e^{−σa ℓ} − 1 and the weight w.
    const auto sample_step = [&](long k, float& m, float& w) {
        float ell, tm;
        if (k > 0 && k < last) {
            ell = dx_f;
            tm = (static_cast<float>(k) + mid_offset) * dx_f;
        } else {
            const double a = steps.begin(k), b = steps.end(k);
            ell = static_cast<float>(b - a);
            tm = static_cast<float>(0.5 * (a + b) - hit.t_enter);
        }
        float sigma_a;
#if defined(__SSE2__)
        if constexpr (simd4) {
            v4 = detail::trilinear4(detail::trilinear_corners(data, frame, 4, q0x + tm * dqx,
                                                              q0y + tm * dqy, q0z + tm * dqz));
            sigma_a = _mm_cvtss_f32(v4);
        } else
#endif
        {
            detail::trilinear_index<NC>(data, frame, nc, q0x + tm * dqx, q0y + tm * dqy,
                                        q0z + tm * dqz, v);
            sigma_a = v[0];
        }
        const float x = sigma_a * ell;
        if (std::fabs(x) < 0.05f) {
            // Series: (1 − e^{−x})/x = 1 − x/2 + x²/6 − x³/24 + O(x⁴/120) = p, so
            // m = −x·p and w = ℓ·p, without cancellation or division (error < 6e-8).
            const float x2 = x * x;
            const float p = (1.0f - 0.5f * x) + x2 * (1.0f / 6.0f - x * (1.0f / 24.0f));
            m = -x * p;
            w = exact ? ell * p : ell;
        } else {
            m = std::exp(-x) - 1.0f;
            w = exact ? -m / sigma_a : ell;
        }
    };

    std::uint64_t samples = 0;
    // Accumulators in double: thousands of steps stay accurate to ~1e-12.
    double T = 1.0;
    double L[NC > 0 ? NC - 1 : max_channels];
    for (int c = 0; c < ne; ++c) L[c] = 0.0;
    if (s.order == MarchOrder::FrontToBack) {
        const double T_min = s.min_transmittance;
        bool terminated = false;
        long next = 0;
#if defined(__SSE2__)
        __m128d L_rg = _mm_setzero_pd(), L_b = _mm_setzero_pd();  // (L[0], L[1]), (L[2], –)
#endif
        for (const RayExtent& e : extents) {
            const long k0 = std::max(next, steps.first_overlapping(e.t0));
            const long k1 = steps.last_overlapping(e.t1);
            for (long k = k0; k <= k1; ++k) {
                float m, w;
                sample_step(k, m, w);
                const double tw = T * double(w);
#if defined(__SSE2__)
                if constexpr (simd4) {
                    // L[c] += tw·v[1 + c]: the same products and sums, two at a time.
                    const __m128d t2 = _mm_set1_pd(tw);
                    const __m128 rg = _mm_shuffle_ps(v4, v4, _MM_SHUFFLE(3, 3, 2, 1));
                    const __m128 bb = _mm_shuffle_ps(v4, v4, _MM_SHUFFLE(3, 3, 3, 3));
                    L_rg = _mm_add_pd(L_rg, _mm_mul_pd(t2, _mm_cvtps_pd(rg)));
                    L_b = _mm_add_pd(L_b, _mm_mul_pd(t2, _mm_cvtps_pd(bb)));
                } else
#endif
                {
                    for (int c = 0; c < ne; ++c) L[c] += tw * double(v[1 + c]);
                }
                T += T * double(m);
                ++samples;
                if (T < T_min) {
                    terminated = true;
                    break;
                }
            }
            next = k1 + 1;
            if (terminated) break;
        }
#if defined(__SSE2__)
        if constexpr (simd4) {
            _mm_storeu_pd(L, L_rg);
            L[2] = _mm_cvtsd_f64(L_b);
        }
#endif
        if (has_wall && !terminated)
            for (int c = 0; c < ne; ++c) L[c] += T * double(L_wall[c]);
    } else {
        // Nilsson & Kinner Eq. 5 as written: from the far end back to the eye.
        if (has_wall)
            for (int c = 0; c < ne; ++c) L[c] = double(L_wall[c]);
        long next = steps.count - 1;
        for (auto it = extents.rbegin(); it != extents.rend(); ++it) {
            const long k1 = std::min(next, steps.last_overlapping(it->t1));
            const long k0 = steps.first_overlapping(it->t0);
            for (long k = k1; k >= k0; --k) {
                float m, w;
                sample_step(k, m, w);
#if defined(__SSE2__)
                if constexpr (simd4) _mm_storeu_ps(v, v4);
#endif
                for (int c = 0; c < ne; ++c) L[c] += L[c] * double(m) + double(w) * double(v[1 + c]);
                T += T * double(m);
                ++samples;
            }
            next = k0 - 1;
        }
    }
    for (int c = 0; c < ne; ++c) L_out[c] = static_cast<float>(L[c] * double(T_ambient));
    result.transmittance = static_cast<float>(T * double(T_ambient));
    result.samples = samples;
    return result;
}

}  // namespace

Marcher::Marcher(const GridMedium& medium, const MarchSettings& settings,
                 const WallLighting* walls)
    : medium_(medium), settings_(settings), walls_(walls) {
    if (!(settings.step_m > 0.0) || !std::isfinite(settings.step_m))
        throw InvalidParameter("MarchSettings::step_m",
                               metres(settings.step_m) + ": the step must be > 0 metres");
    if (settings.step_m < 1e-4 * medium.voxel_size_m())
        throw InvalidParameter("MarchSettings::step_m",
                               metres(settings.step_m) + ": more than 10000 steps per voxel; use a larger step");
    if (!(settings.min_transmittance >= 0.0 && settings.min_transmittance < 1.0))
        throw InvalidParameter("MarchSettings::min_transmittance", "must lie in [0, 1)");
    if (!(settings.ambient_sigma_a_per_m >= 0.0) || !std::isfinite(settings.ambient_sigma_a_per_m))
        throw InvalidParameter("MarchSettings::ambient_sigma_a_per_m", "must be finite and >= 0 per metre");
    if (medium.channel_count() > max_channels)
        throw Error(ErrorKind::InvalidArgument, "too many channels for the marcher");
}

MarchResult Marcher::integrate(const Ray& ray, double t0, double t1, float* L_out,
                               double jitter) const {
    if (!(jitter > 0.0 && jitter <= 1.0)) jitter = 1.0;
    switch (medium_.channel_count()) {
        case 4: return march<4>(medium_, settings_, walls_, ray, t0, t1, L_out, jitter);
        case 17: return march<17>(medium_, settings_, walls_, ray, t0, t1, L_out, jitter);
        default: return march<0>(medium_, settings_, walls_, ray, t0, t1, L_out, jitter);
    }
}

}  // namespace pyre
