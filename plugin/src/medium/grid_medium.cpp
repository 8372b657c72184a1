#include "pyre/medium/grid_medium.hpp"

#include "pyre/colour/chemiluminescence.hpp"
#include "pyre/core/error.hpp"
#include "pyre/core/invalid_parameter.hpp"
#include "pyre/core/page_memory.hpp"
#include "pyre/colour/temperature_table.hpp"
#include "medium/channel_fill.hpp"
#include "medium/medium_source.hpp"
#include "medium/sparse_lattice.hpp"
#include "medium/sparse_load.hpp"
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

using detail::allocate_zeroed;
using detail::box_target;
using detail::ChannelRecipe;
using detail::fill_channels;
using detail::GridChoice;
using detail::LatticeExtent;
using detail::lattice_extent;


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
    medium.colour_config_ = lookup_string(source, grids.emission, "pyre:ocio_config");
    medium.colour_space_roles_ = lookup_string(source, grids.emission, "pyre:emission_colour_space_roles");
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

    if (const auto sparse = detail::load_sparse(source, grids, extent, L, recipe, options, lattice)) {
        medium.load_peak_bytes_ = sparse->load_peak_bytes;
        medium.sparse_ = sparse->lattice;
        medium.finish();
        return medium;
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
