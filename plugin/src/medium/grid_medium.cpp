#include "pyre/medium/grid_medium.hpp"

#include "pyre/colour/chemiluminescence.hpp"
#include "pyre/core/error.hpp"
#include "pyre/core/invalid_parameter.hpp"
#include "pyre/core/page_memory.hpp"
#include "pyre/colour/temperature_table.hpp"
#include "medium/lattice_fill.hpp"
#include "medium/medium_source.hpp"
#include "medium/sparse_lattice.hpp"
#include "medium/trilinear.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <utility>
#include <stdexcept>
#include <variant>

namespace pyre {

namespace {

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

}  // namespace

std::vector<std::string> GridMedium::grids_needed(const MediumOptions& options,
                                                  const std::vector<std::string>& names_in_file) {
    const auto in_file = [&](const std::string& name) {
        return std::find(names_in_file.begin(), names_in_file.end(), name) != names_in_file.end();
    };
    std::vector<std::string> names{options.density_grid};
    const bool core = !options.emission_core_grid.empty() && in_file(options.emission_core_grid);
    if (options.mode == MediumMode::Rgb) {
        names.push_back(options.emission_grid);
        if (core) names.push_back(options.emission_core_grid);
        return names;
    }
    SpectralBands bands = options.bands;
    if (bands.count == 0) bands.count = 16;
    if (bands.count >= 1 && bands.lambda_max_nm > bands.lambda_min_nm) {
        const auto band_names = bands.grid_names();
        if (std::all_of(band_names.begin(), band_names.end(), in_file)) {
            names.insert(names.end(), band_names.begin(), band_names.end());
            return names;
        }
    }
    names.push_back(options.temperature_grid);
    if (core) names.push_back(options.emission_core_grid);  // unfolded into the bands
    return names;
}

namespace {

// Metadata `key` of `grid` when it has a non-zero / non-empty value there, else the file's.
std::optional<double> lookup_numeric(const detail::MediumSource& source, const std::string& grid,
                                     const std::string& key) {
    if (!grid.empty()) {
        const auto v = detail::numeric_value(source.metadata(grid, key));
        if (v && *v != 0.0) return v;
    }
    return detail::numeric_value(source.metadata("", key));
}

std::string lookup_string(const detail::MediumSource& source, const std::string& grid,
                          const std::string& key) {
    if (!grid.empty()) {
        std::string v = detail::string_value(source.metadata(grid, key));
        if (!v.empty()) return v;
    }
    return detail::string_value(source.metadata("", key));
}

// Half a voxel to add to the lattice's placement: 1/2 for a file in the "corner" voxel
// convention (pyre:voxel_convention), 0 for OpenVDB's "centre" one. Throws
// Error(InputFile) naming the file for any other value.
double voxel_centre_offset(const detail::MediumSource& source) {
    const std::string convention = detail::string_value(source.metadata("", voxel_convention_key));
    if (convention.empty() || convention == "centre") return 0.0;
    if (convention == "corner") return 0.5;
    throw Error(ErrorKind::InputFile, source.path() + ": metadata " + voxel_convention_key + " = '" + convention +
                                          "': expected 'centre' (voxel i centred on index i) or 'corner' (voxel i "
                                          "over [i, i + 1))");
}

// The domain box of the file metadata: none when neither corner is there; throws
// Error(InputFile) naming the file and key when one corner is missing, not a vec3d, not
// finite, or not above the other on every axis.
std::optional<Box> read_domain_box(const detail::MediumSource& source) {
    const detail::VdbMetaValue lo_value = source.metadata("", domain_min_key);
    const detail::VdbMetaValue hi_value = source.metadata("", domain_max_key);
    const bool has_lo = !std::holds_alternative<std::monostate>(lo_value);
    const bool has_hi = !std::holds_alternative<std::monostate>(hi_value);
    if (!has_lo && !has_hi) return std::nullopt;
    const auto corner = [&](const detail::VdbMetaValue& value, const char* key) {
        const std::optional<Vec3> v = detail::vec3_value(value);
        if (!v || !std::isfinite(v->x) || !std::isfinite(v->y) || !std::isfinite(v->z))
            throw Error(ErrorKind::InputFile,
                        source.path() + ": metadata '" + key +
                            "' is missing or not three finite numbers (vec3d, metres); the "
                            "simulation domain needs both '" + domain_min_key + "' and '" +
                            domain_max_key + "'");
        return *v;
    };
    const Box box{corner(lo_value, domain_min_key), corner(hi_value, domain_max_key)};
    if (box.empty())
        throw Error(ErrorKind::InputFile,
                    source.path() + ": metadata '" + domain_min_key + "' must lie below '" +
                        domain_max_key + "' on every axis (the simulation domain is empty)");
    return box;
}

// `name` when the file has it with value type `expected`; throws naming the file, the
// grid and the grids it has when it is missing, or its type when it is another.
std::string require_grid(const detail::MediumSource& source, const std::string& name,
                         const char* expected) {
    const std::string type = source.value_type(name);
    if (type.empty())
        throw Error(ErrorKind::InputFile, source.path() + ": no grid named '" + name +
                                              "'; the file has " + source.describe_grids());
    if (type != expected)
        throw Error(ErrorKind::InputFile, source.path() + ": grid '" + name + "' holds " + type +
                                              " values, expected " + expected);
    return name;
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

// The grids a medium reads, by role (empty: not read), and the channels they make.
struct GridChoice {
    std::string density, emission, temperature, core;
    std::vector<std::string> band_grids;
    std::vector<std::string> channel_names;
    SpectralBands bands;  // spectral mode

    // Every grid read; the first one's index space is the lattice's.
    std::vector<std::string> read() const {
        std::vector<std::string> names;
        if (!emission.empty()) names.push_back(emission);
        if (!temperature.empty()) names.push_back(temperature);
        names.insert(names.end(), band_grids.begin(), band_grids.end());
        if (!core.empty()) names.push_back(core);
        if (!density.empty()) names.push_back(density);
        return names;
    }
};

// Which grids `options` asks for in `source`: density (optional) and the emission
// source of the mode (emission in rgb; band grids, else temperature, in spectral).
GridChoice choose_grids(const detail::MediumSource& source, const MediumOptions& options) {
    const std::string& path = source.path();
    const auto has = [&](const std::string& name) { return !source.value_type(name).empty(); };
    for (const std::string& name : options.required_grids)
        if (!has(name))
            throw Error(ErrorKind::InputFile, path + ": no grid named '" + name + "' (asked for by name); the file has " +
                                                  source.describe_grids());
    GridChoice c;
    if (has(options.density_grid)) {
        c.density = require_grid(source, options.density_grid, "float");
        // A level set holds signed distances, negative inside its surface: as a density it
        // would make σa negative there and the medium gain light.
        if (detail::string_value(source.metadata(c.density, "class")) == "level set")
            throw Error(ErrorKind::InputFile,
                        path + ": grid '" + c.density + "' is a level set (class 'level set': signed distances, " +
                            "negative inside), not a density; convert it to a fog volume first (OpenVDB's " +
                            "tools::sdfToFogVolume) or name the density grid");
    }
    if (options.mode == MediumMode::Rgb) {
        if (!has(options.emission_grid)) {
            std::string hint;
            if (has(options.temperature_grid))
                hint = " (it has '" + options.temperature_grid +
                       "': bake it with `pyre bake`, or render it in spectral mode)";
            throw Error(ErrorKind::InputFile, path + ": no grid named '" + options.emission_grid +
                                                  "' for rgb mode" + hint + "; the file has " +
                                                  source.describe_grids());
        }
        c.emission = require_grid(source, options.emission_grid, "vec3s");
        if (!options.emission_core_grid.empty() && has(options.emission_core_grid))
            c.core = require_grid(source, options.emission_core_grid, "vec3s");
        c.channel_names = {"sigma_a", "emission.r", "emission.g", "emission.b"};
        return c;
    }
    c.bands = options.bands;
    if (c.bands.count == 0) c.bands.count = 16;
    if (c.bands.count < 1 || !(c.bands.lambda_max_nm > c.bands.lambda_min_nm))
        throw InvalidParameter("MediumOptions::bands", "need at least one band and a range with min < max");
    const auto names = c.bands.grid_names();
    if (std::all_of(names.begin(), names.end(), has)) {
        for (const auto& name : names) c.band_grids.push_back(require_grid(source, name, "float"));
    } else {
        if (!has(options.temperature_grid))
            throw Error(ErrorKind::InputFile,
                        path + ": spectral mode needs the band grids (" + names.front() +
                            " …) or a grid named '" + options.temperature_grid +
                            "'; the file has " + source.describe_grids());
        c.temperature = require_grid(source, options.temperature_grid, "float");
        // Band grids hold the chemiluminescence already; from temperature it is
        // unfolded from emission_core (unfold_core_spectrum).
        if (!options.emission_core_grid.empty() && has(options.emission_core_grid))
            c.core = require_grid(source, options.emission_core_grid, "vec3s");
    }
    c.channel_names = {"sigma_a"};
    for (const auto& name : names) c.channel_names.push_back(name);
    return c;
}

// σa per density: the option, else the metadata (density grid, then file), else 1/m.
double read_sigma_a_per_density(const detail::MediumSource& source, const std::string& density,
                                const MediumOptions& options) {
    const bool from_file = !options.sigma_a_per_density_per_m;
    const double k = from_file ? lookup_numeric(source, density, "pyre:sigma_a_per_density").value_or(1.0)
                               : *options.sigma_a_per_density_per_m;
    if (!std::isfinite(k) || k < 0.0) {
        const std::string got = "must be finite and >= 0 (got " + std::to_string(k) + ")";
        if (from_file) throw Error(ErrorKind::InputFile, source.path() + ": metadata pyre:sigma_a_per_density " + got);
        throw InvalidParameter("MediumOptions::sigma_a_per_density_per_m", got);
    }
    return k;
}

// The lattice of `grids`: the union of their active boxes in the first one's space.
// Extents in 64 bits: a legal file may hold voxels near both ends of the int range.
struct LatticeExtent {
    detail::LatticePlacement frame;
    std::int64_t n[3] = {0, 0, 0};
    double voxels() const { return double(n[0]) * double(n[1]) * double(n[2]); }
};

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

// The memory the load needs: the lattice's channels, the temporaries filled alongside
// them (the chemiluminescence's RGB, 3 floats a voxel, and a temperature grid, 1), both
// held until the load ends, and the largest block a resampled grid decodes while it is
// filled (one at a time). Throws InputFile naming `lattice` when it exceeds the limit.
std::uint64_t check_load_memory(const detail::MediumSource& source, const GridChoice& grids,
                                const LatticeExtent& extent, int channel_count, const MediumOptions& options,
                                const std::string& lattice) {
    const double floats_per_voxel =
        channel_count + (grids.core.empty() ? 0 : 3) + (grids.temperature.empty() ? 0 : 1);
    std::uint64_t scratch_bytes = 0;
    for (const auto& grid : grids.read())
        scratch_bytes = std::max(scratch_bytes, source.fill_scratch_bytes(grid, extent.frame));
    const double load_bytes = extent.voxels() * floats_per_voxel * sizeof(float) + double(scratch_bytes);
    if (load_bytes > 1.0e18)  // beyond any machine, and beyond 64-bit sizes
        throw Error(ErrorKind::InputFile, lattice + " is too large to hold in memory");
    const auto peak = static_cast<std::uint64_t>(load_bytes);
    const MemoryLimit limit = options.memory_limit ? *options.memory_limit : MemoryLimit::of_this_process();
    require_memory(options.held_bytes == 0
                       ? lattice
                       : lattice + " (with the " + format_bytes(options.held_bytes) + " the caller holds)",
                   peak + options.held_bytes, limit, ErrorKind::InputFile);
    return peak;
}

// The fills of the lattice's channels (channel 0 sigma_a, then emission RGB or the
// bands), each grid checked as it lands.
// Where a LatticeFill's voxels come from: a grid's values into the voxels
// (MediumSource::fill over a box, or fill_windows over bricks), and each voxel's world
// position (for the messages).
struct FillTarget {
    std::function<void(const std::string& grid, float* dst, std::size_t stride, std::size_t offset, float scale)> fill;
    std::function<Vec3(long voxel)> position;
    std::function<bool(long voxel)> counted;  // the box's own voxels (empty: all)
    long box_voxels = 0;                       // the box's count for messages (0: these)
};

// The target of a dense box of L's shape placed at `frame`.
FillTarget box_target(const detail::MediumSource& source, const detail::LatticePlacement& frame, const DenseLattice& L) {
    return {[&source, &frame](const std::string& grid, float* dst, std::size_t stride, std::size_t offset, float scale) {
                source.fill(grid, frame, dst, stride, offset, scale);
            },
            [&L](long v) {
                const long i = v % L.nx, j = (v / L.nx) % L.ny, k = v / (long(L.nx) * L.ny);
                return L.world_origin + Vec3{double(i), double(j), double(k)} * L.voxel_size_m;
            }};
}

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

// What turns the grids into channels, besides the grids themselves.
struct ChannelRecipe {
    double sigma_a_per_density = 1.0;
    SpectralBands bands;             // spectral mode
    double spectral_scale = 1.0;     // emission from temperature
    float kelvin_per_unit = 1.0f;    // of the temperature grid
};

// The channels of the voxels of `frame` (the whole box, or one block of it) into `L`
// (zeroed, the frame's size): σa from the density, then the emission (rgb, with the
// chemiluminescence added), the band grids, or the emission from temperature.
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

// The sparse layout's load. Every brick the grids' nodes can reach is a candidate;
// where every grid lies on the reference lattice the candidates' windows (9³ voxels
// each) are filled straight from the decoded leaves, a batch at a time, by the same
// channel fills as the dense lattice; else the box's 64³ blocks that hold candidates
// are filled densely and cut. Either way a brick is kept when a voxel is non-zero.
class SparseLoad {
public:
    SparseLoad(const detail::MediumSource& source, const GridChoice& grids, const LatticeExtent& extent,
               const DenseLattice& box)
        : source_(source), grids_(grids), extent_(extent), box_(box),
          builder_(box.nx, box.ny, box.nz, box.channel_count, box.voxel_size_m, box.world_origin,
                   extent.frame.box.min) {
        // Emission from temperature is zero wherever σa is: the temperature's nodes do not
        // place bricks.
        for (const std::string& grid : grids.read()) {
            windows_ = windows_ && source.fills_windows(grid, extent.frame);
            if (grid == grids.temperature) continue;
            for (detail::VdbIndexBox b : source.node_boxes(grid, extent.frame)) {
                for (int a = 0; a < 3; ++a) {
                    b.min[a] = int(std::max<std::int64_t>(std::int64_t(b.min[a]) - extent.frame.box.min[a], 0));
                    b.max[a] = int(std::min<std::int64_t>(std::int64_t(b.max[a]) - extent.frame.box.min[a],
                                                          extent.n[a] - 1));
                }
                boxes_.push_back(b);
            }
        }
        try {
            // 2²⁶ bricks (780 GB in rgb): beyond any machine, refused by the memory check.
            bricks_ = builder_.candidate_bricks(boxes_, std::uint64_t(1) << 26);
            if (!windows_) blocks_ = builder_.blocks_covering(boxes_);
        } catch (const std::length_error&) {
            too_large_ = true;  // refused by check_memory, with the bound below
        }
    }

    // The most the bricks can take (every candidate stored, and the zero brick).
    double brick_bytes_bound() const {
        const double bricks = too_large_ ? builder_.candidate_count(boxes_) : double(bricks_.size());
        return (bricks + 1.0) * detail::SparseLattice::stored_voxels * box_.channel_count * sizeof(float);
    }

    // The load's peak: the bricks' bound, one batch (or block) of channels and
    // temporaries (the chemiluminescence's RGB, a temperature grid), the largest decoded
    // block of a resampled grid, the candidates and the nodes. Throws InputFile naming
    // `lattice` when it exceeds the limit.
    std::uint64_t check_memory(const MediumOptions& options, const std::string& lattice) const {
        const double floats_per_voxel =
            box_.channel_count + (grids_.core.empty() ? 0 : 3) + (grids_.temperature.empty() ? 0 : 1);
        const double batch_voxels = windows_ ? double(batch_bricks()) * detail::SparseLattice::stored_voxels
                                             : std::pow(double(detail::SparseLatticeBuilder::block_voxels + 1), 3);
        const double nodes = double(bricks_.size()) / detail::SparseLattice::node_slots * 8.0 *
                                 sizeof(detail::SparseLattice::Node) + sizeof(detail::SparseLattice::Node);
        std::uint64_t scratch_bytes = 0;
        if (!blocks_.empty())
            for (const auto& grid : grids_.read())
                scratch_bytes = std::max(scratch_bytes, source_.fill_scratch_bytes(grid, block_frame(blocks_.front())));
        const double bytes = brick_bytes_bound() + nodes + batch_voxels * floats_per_voxel * sizeof(float) +
                             double(bricks_.size()) * 2 * sizeof(bricks_[0]) + double(scratch_bytes);
        if (bytes > 1.0e18) throw Error(ErrorKind::InputFile, lattice + " is too large to hold in memory");
        const auto peak = static_cast<std::uint64_t>(bytes);
        const MemoryLimit limit = options.memory_limit ? *options.memory_limit : MemoryLimit::of_this_process();
        const std::string what = lattice + " in sparse bricks";
        require_memory(options.held_bytes == 0
                           ? what
                           : what + " (with the " + format_bytes(options.held_bytes) + " the caller holds)",
                       peak + options.held_bytes, limit, ErrorKind::InputFile);
        return peak;
    }

    std::shared_ptr<const detail::SparseLattice> build(const ChannelRecipe& recipe) {
        if (too_large_)
            throw Error(ErrorKind::InputFile, source_.path() + ": the medium would need more than 2^26 sparse bricks (" +
                                                  format_bytes(std::uint64_t(brick_bytes_bound())) + ")");
        if (windows_)
            build_from_windows(recipe);
        else
            build_from_blocks(recipe);
        return std::make_shared<const detail::SparseLattice>(builder_.finish());
    }

private:
    // Candidates per batch: about 32 MiB of channels.
    std::size_t batch_bricks() const {
        const std::size_t per = std::size_t(detail::SparseLattice::stored_voxels) * std::size_t(box_.channel_count) *
                                sizeof(float);
        return std::max<std::size_t>(1, std::min(bricks_.size(), std::max<std::size_t>(64, (std::size_t(32) << 20) / per)));
    }

    void build_from_windows(const ChannelRecipe& recipe) {
        constexpr int S = detail::SparseLattice::stored_side;
        DenseLattice batch;
        batch.channel_count = box_.channel_count;
        batch.voxel_size_m = box_.voxel_size_m;
        batch.ny = batch.nz = 1;
        std::vector<std::array<int, 3>> bricks, origins, first_voxels;
        const double h = box_.voxel_size_m;
        for (std::size_t start = 0; start < bricks_.size(); start += batch_bricks()) {
            const std::size_t end = std::min(bricks_.size(), start + batch_bricks());
            bricks.assign(bricks_.begin() + long(start), bricks_.begin() + long(end));
            origins.clear();
            first_voxels.clear();
            for (const auto& b : bricks) {
                const std::array<int, 3> v = builder_.brick_first_voxel(b);
                first_voxels.push_back(v);
                origins.push_back({extent_.frame.box.min[0] + v[0], extent_.frame.box.min[1] + v[1],
                                   extent_.frame.box.min[2] + v[2]});
            }
            batch.nx = int(bricks.size()) * detail::SparseLattice::stored_voxels;
            zero(batch, std::size_t(batch.nx) * std::size_t(batch.channel_count));
            FillTarget target{
                [&](const std::string& grid, float* dst, std::size_t stride, std::size_t offset, float scale) {
                    source_.fill_windows(grid, extent_.frame, origins, dst, stride, offset, scale);
                },
                [&](long v) {
                    const auto& f = first_voxels[std::size_t(v / detail::SparseLattice::stored_voxels)];
                    const long p = v % detail::SparseLattice::stored_voxels;
                    return box_.world_origin + Vec3(f[0] + p % S, f[1] + (p / S) % S, f[2] + p / (S * S)) * h;
                },
                [&](long v) {  // a brick's own 8³, not its +1 layer
                    const long p = v % detail::SparseLattice::stored_voxels;
                    return p % S < S - 1 && (p / S) % S < S - 1 && p / (S * S) < S - 1;
                },
                long(box_.nx) * long(box_.ny) * long(box_.nz)};
            fill_channels(source_, std::move(target), grids_, recipe, batch);
            builder_.add_windows(bricks, batch.data.data());
        }
    }

    void build_from_blocks(const ChannelRecipe& recipe) {
        DenseLattice block;
        block.channel_count = box_.channel_count;
        block.voxel_size_m = box_.voxel_size_m;
        for (const auto& b : blocks_) {
            block.nx = b.n[0];
            block.ny = b.n[1];
            block.nz = b.n[2];
            block.world_origin = box_.world_origin + Vec3(b.lo[0], b.lo[1], b.lo[2]) * box_.voxel_size_m;
            zero(block, std::size_t(b.n[0]) * std::size_t(b.n[1]) * std::size_t(b.n[2]) *
                            std::size_t(box_.channel_count));
            const detail::LatticePlacement frame = block_frame(b);
            FillTarget target = box_target(source_, frame, block);
            // The block's own voxels: not its +1 layer where that is the next block's.
            int own[3];
            for (int a = 0; a < 3; ++a) {
                const int B = detail::SparseLatticeBuilder::block_voxels;
                const int g = b.lo[a] + builder_align(a);
                own[a] = std::min(b.n[a], (g / B + 1) * B - g);
            }
            target.counted = [own, &block](long v) {
                return v % block.nx < own[0] && (v / block.nx) % block.ny < own[1] && v / (long(block.nx) * block.ny) < own[2];
            };
            target.box_voxels = long(box_.nx) * long(box_.ny) * long(box_.nz);
            fill_channels(source_, std::move(target), grids_, recipe, block);
            builder_.add_block(b, block.data.data());
        }
    }

    // The lattice's voxel x lies at brick coordinate x + align.
    int builder_align(int a) const {
        const int m = extent_.frame.box.min[a];
        return m - (m >= 0 ? m / 8 : -((-m + 7) / 8)) * 8;
    }

    // L's data as n zeros (reused from batch to batch), zeroed on all cores.
    static void zero(DenseLattice& L, std::size_t n) {
        if (L.data.size() != n) L.data.resize(n);  // uninitialised
        float* p = L.data.data();
        constexpr long chunk = 1L << 16;
        const long chunks = (long(n) + chunk - 1) / chunk;
#pragma omp parallel for schedule(static)
        for (long c = 0; c < chunks; ++c)
            std::memset(p + c * chunk, 0, std::size_t(std::min(long(n), (c + 1) * chunk) - c * chunk) * sizeof(float));
    }

    // The block's voxels as a placement in the reference grid's index space.
    detail::LatticePlacement block_frame(const detail::SparseLatticeBuilder::Block& b) const {
        detail::LatticePlacement f = extent_.frame;
        for (int a = 0; a < 3; ++a) {
            f.box.min[a] = extent_.frame.box.min[a] + b.lo[a];
            f.box.max[a] = f.box.min[a] + b.n[a] - 1;
        }
        f.world_origin = extent_.frame.world_origin + Vec3(b.lo[0], b.lo[1], b.lo[2]) * extent_.frame.voxel_size_m;
        return f;
    }

    const detail::MediumSource& source_;
    const GridChoice& grids_;
    const LatticeExtent& extent_;
    const DenseLattice& box_;
    detail::SparseLatticeBuilder builder_;
    std::vector<detail::VdbIndexBox> boxes_;
    std::vector<std::array<int, 3>> bricks_;  // the candidates
    std::vector<detail::SparseLatticeBuilder::Block> blocks_;
    bool windows_ = true;
    bool too_large_ = false;
};

// Whether the sparse layout can hold a box of n voxels a side (node keys: 2²⁸).
bool sparse_can_hold(const LatticeExtent& extent) {
    for (int a = 0; a < 3; ++a)
        if (extent.n[a] > (std::int64_t(1) << 28) - 2 * detail::SparseLattice::brick_voxels) return false;
    return true;
}

}  // namespace

GridMedium GridMedium::from_source(const detail::MediumSource& source, const MediumOptions& options) {
    const std::string& path = source.path();
    const GridChoice grids = choose_grids(source, options);
    GridMedium medium;
    medium.mode_ = options.mode;
    medium.channel_names_ = grids.channel_names;
    medium.bands_ = grids.bands;
    medium.sigma_a_per_density_ = read_sigma_a_per_density(source, grids.density, options);
    for (const char* key : {"pyre:emission_colour_space", "pyre:colour_space", "pyre:colorspace"}) {
        medium.colour_space_ = lookup_string(source, grids.emission, key);
        if (!medium.colour_space_.empty()) break;
    }
    medium.adapting_white_K_ =
        detail::numeric_value(source.metadata("", "pyre:adapting_white_K")).value_or(0.0);
    medium.domain_box_ = read_domain_box(source);
    const double voxel_offset = voxel_centre_offset(source);

    // The box, then its voxels in the layout chosen, the memory checked before either
    // is allocated.
    const LatticeExtent extent = lattice_extent(source, grids.read());
    DenseLattice& L = medium.lattice_;
    L.channel_count = static_cast<int>(medium.channel_names_.size());
    const std::string lattice = path + ": the medium's " + std::to_string(extent.n[0]) + "x" +
                                std::to_string(extent.n[1]) + "x" + std::to_string(extent.n[2]) + " lattice of " +
                                std::to_string(L.channel_count) + " channels";
    const std::uint64_t max_int = std::uint64_t(std::numeric_limits<int>::max());
    if (std::uint64_t(extent.n[0]) > max_int || std::uint64_t(extent.n[1]) > max_int ||
        std::uint64_t(extent.n[2]) > max_int)
        throw Error(ErrorKind::InputFile, lattice + " is too large to hold in memory");
    L.nx = int(extent.n[0]);
    L.ny = int(extent.n[1]);
    L.nz = int(extent.n[2]);
    L.voxel_size_m = extent.frame.voxel_size_m;
    // Blender's convention puts voxel i's centre half a voxel up from OpenVDB's; the
    // grids are filled in their own index spaces, so this moves only the placement.
    L.world_origin = extent.frame.world_origin + Vec3(1, 1, 1) * (voxel_offset * extent.frame.voxel_size_m);

    ChannelRecipe recipe;
    recipe.sigma_a_per_density = medium.sigma_a_per_density_;
    recipe.bands = medium.bands_;
    if (!grids.temperature.empty()) {
        recipe.spectral_scale =
            options.spectral_emission_scale
                ? *options.spectral_emission_scale
                : detail::numeric_value(source.metadata("", "pyre:emission_scale")).value_or(1.0);
        // Kelvin per grid unit (Blender's 0–1 = 0–1000 K grids carry 1000).
        recipe.kelvin_per_unit = static_cast<float>(
            detail::numeric_value(source.metadata("", "pyre:temperature_scale")).value_or(1.0));
    }
    medium.has_density_ = !grids.density.empty();

    if (options.layout != MediumLayout::Dense && sparse_can_hold(extent)) {
        SparseLoad sparse(source, grids, extent, L);
        const double dense_bytes = extent.voxels() * L.channel_count * sizeof(float);
        if (options.layout == MediumLayout::Sparse || dense_bytes > 2.0 * sparse.brick_bytes_bound()) {
            medium.load_peak_bytes_ = sparse.check_memory(options, lattice);
            medium.sparse_ = sparse.build(recipe);
            medium.finish();
            return medium;
        }
    }
    medium.load_peak_bytes_ = check_load_memory(source, grids, extent, L.channel_count, options, lattice);
    allocate_zeroed(L.data, static_cast<std::size_t>(extent.voxels()) * static_cast<std::size_t>(L.channel_count));
    fill_channels(source, box_target(source, extent.frame, L), grids, recipe, L);
    medium.finish();
    return medium;
}

GridMedium GridMedium::from_lattice(DenseLattice lattice, std::vector<std::string> channel_names,
                                    std::string colour_space, MediumLayout layout) {
    if (lattice.nx < 1 || lattice.ny < 1 || lattice.nz < 1 || lattice.channel_count < 2 ||
        !(lattice.voxel_size_m > 0.0) ||
        lattice.data.size() != static_cast<std::size_t>(lattice.nx) * lattice.ny * lattice.nz *
                                   lattice.channel_count ||
        channel_names.size() != static_cast<std::size_t>(lattice.channel_count))
        throw Error(ErrorKind::InvalidArgument, "GridMedium::from_lattice: inconsistent lattice");
    GridMedium medium;
    medium.mode_ = lattice.channel_count == 4 ? MediumMode::Rgb : MediumMode::Spectral;
    medium.lattice_ = std::move(lattice);
    medium.channel_names_ = std::move(channel_names);
    medium.colour_space_ = std::move(colour_space);
    medium.has_density_ = true;
    if (medium.mode_ == MediumMode::Spectral) medium.bands_.count = medium.lattice_.channel_count - 1;
    if (layout == MediumLayout::Sparse) {
        DenseLattice& L = medium.lattice_;
        detail::SparseLatticeBuilder builder(L.nx, L.ny, L.nz, L.channel_count, L.voxel_size_m, L.world_origin,
                                             {0, 0, 0});
        detail::VdbIndexBox all;
        all.min = {0, 0, 0};
        all.max = {L.nx - 1, L.ny - 1, L.nz - 1};
        std::vector<float> block;
        for (const auto& b : builder.blocks_covering({all})) {
            block.resize(std::size_t(b.n[0]) * b.n[1] * b.n[2] * std::size_t(L.channel_count));
            float* out = block.data();
            for (int z = 0; z < b.n[2]; ++z)
                for (int y = 0; y < b.n[1]; ++y) {
                    const float* row = L.voxel(b.lo[0], b.lo[1] + y, b.lo[2] + z);
                    const std::size_t floats = std::size_t(b.n[0]) * std::size_t(L.channel_count);
                    std::copy(row, row + floats, out);
                    out += floats;
                }
            builder.add_block(b, block.data());
        }
        medium.sparse_ = std::make_shared<const detail::SparseLattice>(builder.finish());
        LatticeData().swap(L.data);
    }
    medium.finish();
    return medium;
}

void GridMedium::finish() {
    const DenseLattice& L = lattice_;
    const double h = L.voxel_size_m;
    bounds_.lo = L.world_origin - Vec3(0.5 * h, 0.5 * h, 0.5 * h);
    bounds_.hi = L.world_origin + Vec3((L.nx - 0.5) * h, (L.ny - 0.5) * h, (L.nz - 0.5) * h);
    if (sparse_) return;  // its bricks carry their maxima
    constexpr int B = BrickMap::brick_voxels;
    BrickMap& M = bricks_;
    M.bx = (L.nx + B - 1) / B;
    M.by = (L.ny + B - 1) / B;
    M.bz = (L.nz + B - 1) / B;
    // A sample in brick k's region touches voxels [kB − 1, kB + B] per axis: the brick's
    // maxima over that box, one axis at a time (max and "any" are exact in any order).
    const auto window = [](int k, int n) {
        return std::pair<int, int>(std::max(0, k * B - 1), std::min(n - 1, k * B + B));
    };
    const int nc = L.channel_count;
    // x: per row (y, z) and brick column kx.
    const std::size_t row_count = static_cast<std::size_t>(L.ny) * L.nz;
    std::vector<float> sx(row_count * M.bx);
    std::vector<std::uint8_t> ex(row_count * M.bx);
#pragma omp parallel for schedule(static)
    for (long r = 0; r < static_cast<long>(row_count); ++r) {
        const float* row = L.data.data() + static_cast<std::size_t>(r) * L.nx * nc;
        for (int kx = 0; kx < M.bx; ++kx) {
            const auto [x0, x1] = window(kx, L.nx);
            float smax = 0.0f;
            unsigned emits = 0;  // no early exit: the loop stays branch-free
            for (int x = x0; x <= x1; ++x) {
                const float* v = row + static_cast<std::size_t>(x) * nc;
                smax = std::max(smax, std::abs(v[0]));
                for (int c = 1; c < nc; ++c) emits |= v[c] != 0.0f ? 1u : 0u;
            }
            sx[static_cast<std::size_t>(r) * M.bx + kx] = smax;
            ex[static_cast<std::size_t>(r) * M.bx + kx] = emits ? 1 : 0;
        }
    }
    // y, then z: the same window maxima over the per-column results. The input is
    // [outer][n along the axis][inner], the output [outer][bricks along it][inner].
    const auto reduce_axis = [&](const std::vector<float>& s_in, const std::vector<std::uint8_t>& e_in,
                                 std::size_t outer, int n, int bricks, std::size_t inner,
                                 std::vector<float>& s_out, std::vector<std::uint8_t>& e_out) {
        s_out.resize(outer * bricks * inner);
        e_out.resize(s_out.size());
#pragma omp parallel for schedule(static)
        for (long ok = 0; ok < static_cast<long>(outer) * bricks; ++ok) {
            const std::size_t o = static_cast<std::size_t>(ok) / bricks;
            const auto [t0, t1] = window(static_cast<int>(ok % bricks), n);
            for (std::size_t in = 0; in < inner; ++in) {
                float smax = 0.0f;
                std::uint8_t emits = 0;
                for (int t = t0; t <= t1; ++t) {
                    const std::size_t i = (o * n + t) * inner + in;
                    smax = std::max(smax, s_in[i]);
                    emits |= e_in[i];
                }
                s_out[static_cast<std::size_t>(ok) * inner + in] = smax;
                e_out[static_cast<std::size_t>(ok) * inner + in] = emits;
            }
        }
    };
    std::vector<float> sy;
    std::vector<std::uint8_t> ey;
    reduce_axis(sx, ex, L.nz, L.ny, M.by, M.bx, sy, ey);
    // z: the bricks, in BrickMap::index order ([kz][ky][kx]).
    reduce_axis(sy, ey, 1, L.nz, M.bz, static_cast<std::size_t>(M.by) * M.bx, M.max_sigma_a, M.emits);
    M.none_empty = true;
    for (std::size_t b = 0; b < M.max_sigma_a.size() && M.none_empty; ++b) M.none_empty = !M.empty(b);
}

int GridMedium::channel_index(const std::string& name) const {
    for (std::size_t c = 0; c < channel_names_.size(); ++c)
        if (channel_names_[c] == name) return static_cast<int>(c);
    return -1;
}

void GridMedium::sample(const Vec3& p, float* out) const {
    const int nc = lattice_.channel_count;
    if (!bounds_.contains(p)) {
        for (int c = 0; c < nc; ++c) out[c] = 0.0f;
        return;
    }
    const double inv_h = 1.0 / lattice_.voxel_size_m;
    const auto qx = static_cast<float>((p.x - lattice_.world_origin.x) * inv_h);
    const auto qy = static_cast<float>((p.y - lattice_.world_origin.y) * inv_h);
    const auto qz = static_cast<float>((p.z - lattice_.world_origin.z) * inv_h);
    if (sparse_) {
        detail::SparseCorners corners(*sparse_);
        detail::trilinear_from<0>(corners(qx, qy, qz), nc, out);
    } else {
        detail::trilinear_from<0>(detail::DenseCorners(lattice_)(qx, qy, qz), nc, out);
    }
}

void GridMedium::for_each_voxel(const std::function<void(int, int, int, const float*)>& visit) const {
    if (sparse_) {
        detail::for_each_stored_voxel(*sparse_, visit);
        return;
    }
    const DenseLattice& L = lattice_;
    for (int z = 0; z < L.nz; ++z)
        for (int y = 0; y < L.ny; ++y)
            for (int x = 0; x < L.nx; ++x) visit(x, y, z, L.voxel(x, y, z));
}

std::uint64_t GridMedium::stored_bytes() const {
    if (sparse_) return sparse_->bytes();
    return lattice_.data.capacity() * sizeof(float) + bricks_.max_sigma_a.capacity() * sizeof(float) +
           bricks_.emits.capacity();
}

void GridMedium::value_range(int channel, const Vec3& lo, const Vec3& hi, float* vmin,
                             float* vmax) const {
    const DenseLattice& L = lattice_;
    if (channel < 0 || channel >= L.channel_count)
        throw Error(ErrorKind::InvalidArgument, "value_range: no channel " + std::to_string(channel));
    const double inv_h = 1.0 / L.voxel_size_m;
    int a[3], b[3];
    const int n[3] = {L.nx, L.ny, L.nz};
    bool outside = false;
    for (int axis = 0; axis < 3; ++axis) {
        const double qlo = (std::max(lo[axis], bounds_.lo[axis]) - L.world_origin[axis]) * inv_h;
        const double qhi = (std::min(hi[axis], bounds_.hi[axis]) - L.world_origin[axis]) * inv_h;
        if (qhi < qlo) outside = true;
        a[axis] = std::clamp(static_cast<int>(std::floor(qlo)), 0, n[axis] - 1);
        b[axis] = std::clamp(static_cast<int>(std::floor(qhi)) + 1, 0, n[axis] - 1);
    }
    // Outside the box every sample is zero.
    const bool touches_outside = outside || !(bounds_.contains(lo) && bounds_.contains(hi));
    float mn = touches_outside ? 0.0f : std::numeric_limits<float>::infinity();
    float mx = touches_outside ? 0.0f : -std::numeric_limits<float>::infinity();
    if (!outside)
        for (int z = a[2]; z <= b[2]; ++z)
            for (int y = a[1]; y <= b[1]; ++y)
                for (int x = a[0]; x <= b[0]; ++x) {
                    const float v = (sparse_ ? sparse_->voxel(x, y, z) : L.voxel(x, y, z))[channel];
                    mn = std::min(mn, v);
                    mx = std::max(mx, v);
                }
    *vmin = mn;
    *vmax = mx;
}

namespace {

// The cells of a grid along `ray` over [ta, tb] (3D DDA, Amanatides & Woo 1987): cell c
// covers [lo_m + c·cell_m, lo_m + (c + 1)·cell_m) per axis, clamped to [first, last].
// With `open_edges` the outermost cells reach on past their bounds (the sparse
// layout's bricks, whose first and last hold the box's outer half voxel: a ray leaving
// them outwards stays in them until tb); without, the walk ends there (the dense brick
// map's cells tile the box exactly). visit(cell, t0, t1) for each, in order.
template <class Visit>
void walk_cells(const Ray& ray, double ta, double tb, const Vec3& lo_m, double cell_m, const int (&first)[3],
                const int (&last)[3], bool open_edges, Visit&& visit) {
    const double scale = 1.0 / cell_m;
    int cell[3], step[3];
    double t_next[3], t_delta[3];
    for (int a = 0; a < 3; ++a) {
        const double d = ray.direction[a] * scale;
        // Position slightly inside the chord to pick the first cell robustly.
        const double g = (ray.origin[a] + ray.direction[a] * ta - lo_m[a]) * scale;
        int c = static_cast<int>(std::floor(g));
        if (d < 0.0 && g == std::floor(g)) c -= 1;  // on a boundary, moving down
        cell[a] = std::clamp(c, first[a], last[a]);
        if (d > 0.0) {
            step[a] = 1;
            t_delta[a] = 1.0 / d;
            t_next[a] = ta + (cell[a] + 1 - g) / d;
        } else if (d < 0.0) {
            step[a] = -1;
            t_delta[a] = -1.0 / d;
            t_next[a] = ta + (cell[a] - g) / d;
        } else {
            step[a] = 0;
            t_delta[a] = std::numeric_limits<double>::infinity();
            t_next[a] = std::numeric_limits<double>::infinity();
        }
    }
    double t = ta;
    while (t < tb) {
        int axis = 0;
        if (t_next[1] < t_next[axis]) axis = 1;
        if (t_next[2] < t_next[axis]) axis = 2;
        const double t_end = std::min(t_next[axis], tb);
        if (t_end > t) visit(cell, t, t_end);
        t = std::max(t, t_end);
        const int next = cell[axis] + step[axis];
        if (next < first[axis] || next > last[axis]) {
            if (!open_edges) break;
            t_next[axis] = std::numeric_limits<double>::infinity();
            continue;
        }
        cell[axis] = next;
        t_next[axis] += t_delta[axis];
    }
}

// Adds [t0, t1] with majorant `max_sigma_a` to `out`, merged with the last extent when
// they touch.
void add_extent(std::vector<RayExtent>& out, double t0, double t1, float max_sigma_a) {
    if (!out.empty() && out.back().t1 >= t0) {
        out.back().t1 = t1;
        out.back().max_sigma_a = std::max(out.back().max_sigma_a, max_sigma_a);
    } else {
        out.push_back({t0, t1, max_sigma_a});
    }
}

}  // namespace

void GridMedium::ray_extents(const Ray& ray, double t_min, double t_max,
                             std::vector<RayExtent>& out) const {
    out.clear();
    const BoxHit hit = intersect(ray, bounds_, t_min, t_max);
    if (!hit.hit) return;
    const DenseLattice& L = lattice_;
    const double h = L.voxel_size_m;
    if (!sparse_) {
        const BrickMap& M = bricks_;
        const int first[3] = {0, 0, 0}, last[3] = {M.bx - 1, M.by - 1, M.bz - 1};
        walk_cells(ray, hit.t_enter, hit.t_exit, bounds_.lo, BrickMap::brick_voxels * h, first, last, false,
                   [&](const int (&cell)[3], double t0, double t1) {
                       const std::size_t b = M.index(cell[0], cell[1], cell[2]);
                       if (!M.empty(b)) add_extent(out, t0, t1, M.max_sigma_a[b]);
                   });
        return;
    }
    // Sparse: nodes, then the bricks of each non-empty node. Cell 0 of either level
    // starts at brick coordinate 0, lattice voxel −align.
    const detail::SparseLattice& S = *sparse_;
    using SL = detail::SparseLattice;
    const Vec3 lo_m = L.world_origin - Vec3(S.align[0], S.align[1], S.align[2]) * h;
    const int n[3] = {L.nx, L.ny, L.nz};
    int last_brick[3], last_node[3];
    for (int a = 0; a < 3; ++a) {
        last_brick[a] = (n[a] - 1 + S.align[a]) >> SL::log2_brick;
        last_node[a] = last_brick[a] >> SL::log2_node;
    }
    const int origin[3] = {0, 0, 0};
    walk_cells(ray, hit.t_enter, hit.t_exit, lo_m, SL::node_bricks * SL::brick_voxels * h, origin, last_node, true,
               [&](const int (&node)[3], double t0, double t1) {
                   const std::uint32_t found = S.node_at(node[0], node[1], node[2]);
                   if (found == SL::no_node) return;
                   const SL::Node& N = S.nodes[found];
                   if (N.max_sigma_a == 0.0f && !N.emits) return;
                   int first[3], last[3];
                   for (int a = 0; a < 3; ++a) {
                       first[a] = node[a] << SL::log2_node;
                       last[a] = std::min(last_brick[a], first[a] + SL::node_bricks - 1);
                   }
                   walk_cells(ray, t0, t1, lo_m, SL::brick_voxels * h, first, last, true,
                              [&](const int (&brick)[3], double b0, double b1) {
                                  constexpr int m = SL::node_bricks - 1;
                                  const std::uint32_t b = N.bricks[std::size_t(
                                      (((brick[2] & m) << SL::log2_node) | (brick[1] & m)) << SL::log2_node |
                                      (brick[0] & m))];
                                  if (b == SL::zero_brick) return;
                                  if (S.brick_max_sigma_a[b] == 0.0f && !S.brick_emits[b]) return;
                                  add_extent(out, b0, b1, S.brick_max_sigma_a[b]);
                              });
               });
}

}  // namespace pyre
