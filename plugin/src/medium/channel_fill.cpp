#include "medium/channel_fill.hpp"

#include "pyre/colour/chemiluminescence.hpp"
#include "pyre/colour/temperature_table.hpp"
#include "pyre/core/error.hpp"
#include "medium/lattice_fill.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <utility>

namespace pyre::detail {

namespace {

// The black-body band table for `bands`, built once per band set (frames of a
// sequence share it; building it integrates the observer table once per band).
const TemperatureTable& band_table(const SpectralBands& bands) {
    static std::mutex mutex;
    static std::vector<std::pair<std::array<double, 3>, std::unique_ptr<TemperatureTable>>> cache;
    const std::array<double, 3> key{double(bands.count), bands.lambda_min_nm, bands.lambda_max_nm};
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& entry : cache)
        if (entry.first == key) return *entry.second;
    cache.emplace_back(key, std::make_unique<TemperatureTable>(TemperatureTable::blackbody_bands(bands)));
    return *cache.back().second;
}

// Throws Error(Numerical) naming the file, the grid, how many voxels hold a non-finite
// (or, when `non_negative`, negative) value among channels [offset, offset + width) and
// where the first one lies, so that a bad value is never rendered as a NaN pixel.
// `counted` (when given) says which of the n voxels are the box's own (a voxel held
// twice, in a brick's +1 layer, is counted where it is its brick's own), and
// `box_voxels` (when > 0) how many the box has, for the message.
void require_valid_values(const std::string& path, const std::string& grid, long n,
                          const std::function<Vec3(long)>& position, const std::function<bool(long)>& counted,
                          long box_voxels, const float* values, std::size_t stride, std::size_t offset, int width,
                          bool non_negative) {
    long bad = 0, first = n;
#pragma omp parallel for schedule(static) reduction(+ : bad) reduction(min : first)
    for (long v = 0; v < n; ++v) {
        const float* x = values + std::size_t(v) * stride + offset;
        bool ok = true;
        for (int c = 0; c < width; ++c) ok = ok && std::isfinite(x[c]) && (!non_negative || x[c] >= 0.0f);
        if (!ok && (!counted || counted(v))) {
            ++bad;
            first = std::min(first, v);
        }
    }
    if (box_voxels > 0) n = box_voxels;
    if (bad == 0) return;
    const Vec3 at = position(first);
    char where[160];
    std::snprintf(where, sizeof where, "first at (%.6g, %.6g, %.6g) m", at.x, at.y, at.z);
    throw Error(ErrorKind::Numerical, path + ": grid '" + grid + "' holds " + std::to_string(bad) + " " +
                                          (non_negative ? "non-finite or negative" : "non-finite") + " value" +
                                          (bad == 1 ? "" : "s") + " of " + std::to_string(n) +
                                          " voxels (" + where + ")");
}

// The chemiluminescence's RGB per unit sheet radiance, from grid `core`'s metadata
// (written by the baker): what spectral mode needs to spread emission_core over bands.
void require_core_rgb_per_radiance(const detail::MediumSource& source, const std::string& core, double (&c)[3]) {
    const char* keys[3] = {"pyre:core_rgb_per_radiance_r", "pyre:core_rgb_per_radiance_g",
                           "pyre:core_rgb_per_radiance_b"};
    for (int k = 0; k < 3; ++k) {
        const auto value = detail::numeric_value(source.metadata(core, keys[k]));
        if (!value)
            throw Error(ErrorKind::InputFile,
                        source.path() + ": grid '" + core + "' has no " + keys[k] +
                            " metadata, so spectral mode cannot spread it over wavelengths; "
                            "re-bake it with pyre bake, or render it in rgb mode");
        c[k] = *value;
    }
}

// The fills of the lattice's channels (channel 0 sigma_a, then emission RGB or the
// bands), each grid checked as it lands.
class LatticeFill {
public:
    // L's voxels (channel_count floats each) are the target's; only their count matters
    // (nx·ny·nz).
    LatticeFill(const detail::MediumSource& source, FillTarget target, DenseLattice& L)
        : source_(source), target_(std::move(target)), L_(L), nc_(static_cast<std::size_t>(L.channel_count)),
          n_(long(L.nx) * long(L.ny) * long(L.nz)) {}

    // sigma_a = density x k into channel 0. The density is checked before k scales it:
    // k = 0 would hide nothing (0 x NaN is NaN) but a negative density would turn into
    // a negative sigma_a.
    void absorption(const std::string& density, double sigma_a_per_density) {
        float* data = L_.data.data();
        target_.fill(density, data, nc_, 0, 1.0f);
        check(density, data, nc_, 0, 1, /*non_negative=*/true);
        const float k = static_cast<float>(sigma_a_per_density);
        const long n = n_;
        const std::size_t nc = nc_;
#pragma omp parallel for schedule(static)
        for (long v = 0; v < n; ++v) data[static_cast<std::size_t>(v) * nc] *= k;
        // A finite density times a huge k can overflow float: infinite sigma_a would
        // march to NaN pixels.
        try {
            check(density, data, nc_, 0, 1, /*non_negative=*/true);
        } catch (const Error& e) {
            char factor[64];
            std::snprintf(factor, sizeof factor, "%.6g", sigma_a_per_density);
            throw Error(ErrorKind::Numerical, std::string(e.what()) + " once multiplied by the absorption per density " +
                                                  factor + " /m: sigma_a overflows 32-bit floats; the absorption "
                                                  "per density is too large");
        }
    }
    // Emission RGB into channels 1-3 (wide-gamut RGB may be < 0).
    void emission(const std::string& grid) {
        target_.fill(grid, L_.data.data(), nc_, 1, 1.0f);
        check(grid, L_.data.data(), nc_, 1, 3, /*non_negative=*/false);
    }
    // The chemiluminescence resampled onto the lattice, three floats per voxel.
    LatticeData core(const std::string& grid) {
        LatticeData rgb;
        allocate_zeroed(rgb, static_cast<std::size_t>(n_) * 3);
        target_.fill(grid, rgb.data(), 3, 0, 1.0f);
        check(grid, rgb.data(), 3, 0, 3, /*non_negative=*/false);
        return rgb;
    }
    // rgb: emission + emission_core, so that the march still fetches four channels.
    void add_core_to_emission(const LatticeData& core_rgb) {
        float* data = L_.data.data();
        const float* c = core_rgb.data();
        const long n = n_;
        const std::size_t nc = nc_;
#pragma omp parallel for schedule(static)
        for (long v = 0; v < n; ++v)
            for (int k = 0; k < 3; ++k) data[static_cast<std::size_t>(v) * nc + 1 + k] += c[v * 3 + k];
    }
    // Band grid b into channel 1 + b.
    void band(const std::string& grid, std::size_t b) {
        target_.fill(grid, L_.data.data(), nc_, 1 + b, 1.0f);
        check(grid, L_.data.data(), nc_, 1 + b, 1, /*non_negative=*/true);
    }
    // Spectral mode from temperature: Kirchhoff's sigma_a B_lambda(T) per band x `scale`,
    // and the chemiluminescence of grid `core` (filled into `core_rgb`; none when empty)
    // unfolded over the bands.
    void emission_from_temperature(const std::string& grid, float kelvin_per_unit, double scale,
                                   const SpectralBands& bands, const std::string& core, const LatticeData& core_rgb) {
        LatticeData T;
        allocate_zeroed(T, static_cast<std::size_t>(n_));
        target_.fill(grid, T.data(), 1, 0, kelvin_per_unit);
        check(grid, T.data(), 1, 0, 1, /*non_negative=*/true);
        detail::emission_from_temperature(band_table(bands), T.data(), n_, static_cast<float>(scale), bands.count,
                                          L_.data.data(), nc_);
        if (core.empty()) return;
        double rgb_per_radiance[3];
        require_core_rgb_per_radiance(source_, core, rgb_per_radiance);
        detail::unfold_core_spectrum(core_rgb.data(), n_, rgb_per_radiance, scale,
                                     Chemiluminescence::methane_air_stoichiometric().band_fractions(bands),
                                     L_.data.data(), nc_);
    }

private:
    void check(const std::string& grid, const float* values, std::size_t stride, std::size_t offset, int width,
               bool non_negative) const {
        require_valid_values(source_.path(), grid, n_, target_.position, target_.counted, target_.box_voxels, values,
                             stride, offset, width, non_negative);
    }
    const detail::MediumSource& source_;
    FillTarget target_;
    DenseLattice& L_;
    std::size_t nc_;
    long n_;
};


}  // namespace

// `v` resized to `n` zeros: huge pages (LatticeData's allocator), first touched and
// zeroed on all cores, a huge page at a time (a serial zero fill of a large lattice is
// a visible share of the load time).
void allocate_zeroed(LatticeData& v, std::size_t n) {
    LatticeData().swap(v);
    v.resize(n);  // uninitialised
    float* p = v.data();
    constexpr long chunk = 1L << 19;  // floats (2 MiB)
    const long chunks = (static_cast<long>(n) + chunk - 1) / chunk;
#pragma omp parallel for schedule(static)
    for (long c = 0; c < chunks; ++c) {
        const long begin = c * chunk;
        const long end = std::min(static_cast<long>(n), begin + chunk);
        std::memset(p + begin, 0, static_cast<std::size_t>(end - begin) * sizeof(float));
    }
}

LatticeExtent lattice_extent(const detail::MediumSource& source, const std::vector<std::string>& grids) {
    LatticeExtent e;
    e.frame = source.placement(grids);
    if (e.frame.box.empty()) {
        std::string names;
        for (const auto& g : grids) names += (names.empty() ? "" : ", ") + g;
        throw Error(ErrorKind::InputFile,
                    source.path() + ": grids " + names + " have no active voxels: the medium is empty");
    }
    for (int a = 0; a < 3; ++a) e.n[a] = std::int64_t(e.frame.box.max[a]) - std::int64_t(e.frame.box.min[a]) + 1;
    return e;
}

FillTarget box_target(const detail::MediumSource& source, const detail::LatticePlacement& frame, const DenseLattice& L) {
    return {[&source, &frame](const std::string& grid, float* dst, std::size_t stride, std::size_t offset, float scale) {
                source.fill(grid, frame, dst, stride, offset, scale);
            },
            [&L](long v) {
                const long i = v % L.nx, j = (v / L.nx) % L.ny, k = v / (long(L.nx) * L.ny);
                return L.world_origin + Vec3{double(i), double(j), double(k)} * L.voxel_size_m;
            },
            {},  // every voxel counted
            0};
}

void fill_channels(const detail::MediumSource& source, FillTarget target, const GridChoice& grids,
                   const ChannelRecipe& recipe, DenseLattice& L) {
    LatticeFill fill(source, std::move(target), L);
    if (!grids.density.empty()) fill.absorption(grids.density, recipe.sigma_a_per_density);
    if (!grids.emission.empty()) fill.emission(grids.emission);
    LatticeData core_rgb;
    if (!grids.core.empty()) core_rgb = fill.core(grids.core);
    if (!grids.core.empty() && !grids.emission.empty()) fill.add_core_to_emission(core_rgb);
    for (std::size_t b = 0; b < grids.band_grids.size(); ++b) fill.band(grids.band_grids[b], b);
    if (!grids.temperature.empty())
        fill.emission_from_temperature(grids.temperature, recipe.kelvin_per_unit, recipe.spectral_scale, recipe.bands,
                                       grids.core, core_rgb);
}

}  // namespace pyre::detail
