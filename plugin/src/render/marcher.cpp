#include "pyre/render/marcher.hpp"

#include "pyre/core/error.hpp"
#include "pyre/core/invalid_parameter.hpp"
#include "pyre/render/walls.hpp"
#include "render/march_kernel.hpp"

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

using detail::StepLattice;
using detail::StepTransfer;
constexpr int max_channels = detail::kMaxMarchChannels;

// The wall the ray ends on: where it leaves the room (which holds the medium's box),
// if that face is lit; its radiance in L.
struct WallSeen {
    bool visible = false;
    BoxHit room;
    float L[max_channels];
};
void see_wall(const WallLighting* walls, const Ray& ray, double t0, double t1, WallSeen& out) {
    if (!walls) return;
    out.room = intersect(ray, walls->room().box, t0, t1);
    out.visible = out.room.hit && out.room.leaves_box && walls->enabled(out.room.exit_face);
    if (out.visible) walls->radiance(out.room.exit_face, ray.at(out.room.t_exit), out.L);
}

// Front to back over the extents' steps: L += T·w·e, T += T·m, stopping once T falls
// below T_min. Returns whether it stopped early; T and the sample count are updated.
template <class Kernel, class SampleStep>
PYRE_MARCH_INLINE bool march_front_to_back(Kernel& kernel, const std::vector<RayExtent>& extents, const StepLattice& steps,
                         double T_min, SampleStep&& sample_step, double& T, std::uint64_t& samples) {
    kernel.start(nullptr);
    bool terminated = false;
    long next = 0;
    for (const RayExtent& e : extents) {
        const long k0 = std::max(next, steps.first_overlapping(e.t0));
        const long k1 = steps.last_overlapping(e.t1);
        for (long k = k0; k <= k1; ++k) {
            const StepTransfer st = sample_step(k);
            kernel.add_front(T * double(st.w));
            T += T * double(st.m);
            ++samples;
            if (T < T_min) {
                terminated = true;
                break;
            }
        }
        next = k1 + 1;
        if (terminated) break;
    }
    kernel.finish_front();
    return terminated;
}

// Nilsson & Kinner Eq. 5 as written: from the far end (the wall's radiance, or 0) back
// to the eye, L += L·m + w·e.
template <class Kernel, class SampleStep>
PYRE_MARCH_INLINE void march_back_to_front(Kernel& kernel, const std::vector<RayExtent>& extents, const StepLattice& steps,
                         const float* L_wall, SampleStep&& sample_step, double& T, std::uint64_t& samples) {
    kernel.start(L_wall);
    long next = steps.count - 1;
    for (auto it = extents.rbegin(); it != extents.rend(); ++it) {
        const long k1 = std::min(next, steps.last_overlapping(it->t1));
        const long k0 = steps.first_overlapping(it->t0);
        for (long k = k1; k >= k0; --k) {
            const StepTransfer st = sample_step(k);
            kernel.add_back(double(st.m), double(st.w));
            T += T * double(st.m);
            ++samples;
        }
        next = k0 - 1;
    }
}

// On x86-64 Linux with GCC the march is compiled twice, for the baseline instruction set
// and for x86-64-v3 (AVX2, FMA), and the dynamic loader picks the one the machine runs
// (an ifunc): about 15 % faster where AVX2 is there. The two differ in the last bits of
// a result (the second contracts a·b + c into one rounding).
#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__) && !defined(__clang__)
#define PYRE_MARCH_CLONES __attribute__((target_clones("default", "arch=x86-64-v3")))
#else
#define PYRE_MARCH_CLONES
#endif
#if defined(__GNUC__)
#define PYRE_MARCH_LAMBDA_INLINE __attribute__((always_inline))
#else
#define PYRE_MARCH_LAMBDA_INLINE
#endif

// The march, written once for both layouts of the medium (Corners: detail::DenseCorners
// or detail::SparseCorners).
template <int NC, class Corners>
PYRE_MARCH_CLONES
MarchResult march(const GridMedium& medium, const Corners& corners, const MarchSettings& s,
                  const WallLighting* walls, const Ray& ray, double t0, double t1, float* L_out, double jitter) {
    const DenseLattice& lat = medium.lattice();  // the box (both layouts)
    detail::ChannelKernel<NC, Corners> kernel(corners, lat.channel_count);
    const int ne = kernel.emission_channels();
    MarchResult result;
    for (int c = 0; c < ne; ++c) L_out[c] = 0.0f;
    const BoxHit hit = intersect(ray, medium.bounds(), t0, t1);
    result.box = hit;
    const double sigma_amb = s.ambient_sigma_a_per_m;
    // Energy lost between the near plane (t0) and t.
    const auto ambient_to = [&](double t) {
        return sigma_amb > 0.0 ? static_cast<float>(std::exp(-sigma_amb * (t - t0))) : 1.0f;
    };
    WallSeen wall;
    see_wall(walls, ray, t0, t1, wall);
    result.hit_wall = wall.visible;
    if (!hit.hit) {
        // Only the ambient medium: its transmittance over the whole segment, and the
        // wall seen through it up to the room's entry.
        result.transmittance = ambient_to(t1);
        if (wall.visible) {
            const float T_room = ambient_to(wall.room.t_enter);
            for (int c = 0; c < ne; ++c) L_out[c] = wall.L[c] * T_room;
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
    // Full interior steps (1 <= k < count − 1) have length Δx and midpoints at
    // (k − ½ + u)·Δx from the chord start; the first and last steps are computed in full.
    const float dx_f = static_cast<float>(s.step_m);
    const float mid_offset = static_cast<float>(jitter - 0.5);
    const long last = steps.count - 1;
    // One step: the medium at its midpoint (into the kernel) and its transfer.
    const auto sample_step = [&](long k) PYRE_MARCH_LAMBDA_INLINE {
        float ell, tm;
        if (k > 0 && k < last) {
            ell = dx_f;
            tm = (static_cast<float>(k) + mid_offset) * dx_f;
        } else {
            const double a = steps.begin(k), b = steps.end(k);
            ell = static_cast<float>(b - a);
            tm = static_cast<float>(0.5 * (a + b) - hit.t_enter);
        }
        const float sigma_a = kernel.fetch(q0x + tm * dqx, q0y + tm * dqy, q0z + tm * dqz);
        return detail::step_transfer(sigma_a, ell, exact);
    };

    std::uint64_t samples = 0;
    double T = 1.0;
    if (s.order == MarchOrder::FrontToBack) {
        const bool terminated =
            march_front_to_back(kernel, extents, steps, s.min_transmittance, sample_step, T, samples);
        if (wall.visible && !terminated)
            for (int c = 0; c < ne; ++c) kernel.sum(c) += T * double(wall.L[c]);
    } else {
        march_back_to_front(kernel, extents, steps, wall.visible ? wall.L : nullptr, sample_step, T, samples);
    }
    for (int c = 0; c < ne; ++c) L_out[c] = static_cast<float>(kernel.sum(c) * double(T_ambient));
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
    const auto with = [&](const auto& corners) {
        switch (medium_.channel_count()) {
            case 4: return march<4>(medium_, corners, settings_, walls_, ray, t0, t1, L_out, jitter);
            case 17: return march<17>(medium_, corners, settings_, walls_, ray, t0, t1, L_out, jitter);
            default: return march<0>(medium_, corners, settings_, walls_, ray, t0, t1, L_out, jitter);
        }
    };
    if (const detail::SparseLattice* sparse = medium_.sparse_lattice()) return with(detail::SparseCorners(*sparse));
    return with(detail::DenseCorners(medium_.lattice()));
}

}  // namespace pyre
