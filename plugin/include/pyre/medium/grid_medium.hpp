#pragma once
// The emitting–absorbing medium the marcher integrates (the medium describes; the
// integrator estimates). It answers σa and the emission coefficient at world points:
// the active bounding box of the grids it reads, widened by ½ voxel (OpenVDB voxel
// centres sit at index × voxel size), sampled trilinearly with clamp-to-edge inside
// the box and zero outside. The values are held in one of two layouts, the same
// voxels either way (tested to give the same bits): densely over the whole box, all
// channels of a voxel side by side, with a brick map of per-brick maxima for
// empty-space skipping and majorants; or sparsely, in bricks of 8³ voxels stored only
// where a sample can be non-zero, with maxima per brick and per node of 16³ bricks
// (memory that follows the active voxels, not the box). MediumOptions::layout chooses.
#include "pyre/core/enum_names.hpp"
#include "pyre/core/memory_limit.hpp"
#include "pyre/core/page_memory.hpp"
#include "pyre/core/ray.hpp"
#include "pyre/colour/spectrum.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pyre {

namespace detail {
class MediumSource;
struct SparseLattice;
}

enum class MediumMode {
    Rgb,       // `emission` (vec3s, already contains σa) + `density`
    Spectral,  // `emission_<nm>nm` band grids or `temperature`, + `density`
};
inline constexpr EnumName<MediumMode> kMediumModeNames[] = {{MediumMode::Rgb, "rgb"}, {MediumMode::Spectral, "spectral"}};

// How the medium holds its voxels (docs/render.md, "Layouts").
enum class MediumLayout {
    Auto,    // dense when the dense lattice needs at most twice the sparse bricks' memory
    Dense,   // the whole box (the POV-Ray export needs it)
    Sparse,  // bricks where a sample can be non-zero
};
inline constexpr EnumName<MediumLayout> kMediumLayoutNames[] = {
    {MediumLayout::Auto, "auto"}, {MediumLayout::Dense, "dense"}, {MediumLayout::Sparse, "sparse"}};

// Which grids to read and how to interpret them.
struct MediumOptions {
    MediumLayout layout = MediumLayout::Auto;
    MediumMode mode = MediumMode::Rgb;
    std::string emission_grid = "emission";
    std::string density_grid = "density";
    std::string temperature_grid = "temperature";
    // The reaction sheet's chemiluminescence (vec3s, docs/blue_core.md), folded in at
    // load when the file has it: rgb mode adds it to `emission`; spectral mode from
    // `temperature` adds its spectrum to each band; spectral mode from band grids
    // leaves it out (the band grids already hold it). Empty: never folded.
    std::string emission_core_grid = "emission_core";
    // Grids the caller named on purpose (not by default): a file without one of them is
    // refused (Error(InputFile) naming it) rather than read without it.
    std::vector<std::string> required_grids;
    // σa = density × this (1/m). Empty: the file's `pyre:sigma_a_per_density`
    // metadata, else 1. An artistic control: it changes absorption only, never emission.
    std::optional<double> sigma_a_per_density_per_m;
    // Spectral mode: the bands integrated (count 0 = 16 over 380–780 nm). From
    // `temperature` each channel is scale · σa · ∫_band L_λ(T) dλ (Kirchhoff: emission =
    // absorption × Planck), in W·m⁻²·sr⁻¹ per metre of path; band grids
    // `emission_<nm>nm` named by bands.grid_names() are used as they are.
    SpectralBands bands;
    // Multiplier on physical units (the baker's emission scale; the file's
    // `pyre:emission_scale` metadata when empty).
    std::optional<double> spectral_emission_scale;
    // The memory the load may use: the dense lattice and its temporaries
    // (GridMedium::load_peak_bytes) plus `held_bytes`. Empty:
    // MemoryLimit::of_this_process() at load. A load needing more is refused with
    // Error(InputFile) naming the file, the lattice and both figures, before anything is
    // allocated.
    std::optional<MemoryLimit> memory_limit;
    // What the caller holds, or will hold, besides the medium while it lives (its
    // process, its images), counted with the load against memory_limit.
    std::uint64_t held_bytes = 0;
};

// An allocator whose resize() leaves new floats uninitialised, for buffers that are
// filled whole right after (the lattice is zeroed on all cores, not in one thread), and
// whose large blocks lie on whole huge pages (detail::allocate_huge_page_aligned).
template <class T>
struct UninitialisedAllocator : std::allocator<T> {
    template <class U>
    struct rebind {
        using other = UninitialisedAllocator<U>;
    };
    UninitialisedAllocator() = default;
    template <class U>
    UninitialisedAllocator(const UninitialisedAllocator<U>&) noexcept {}
    T* allocate(std::size_t n) {
        if (n > std::size_t(-1) / sizeof(T)) throw std::bad_alloc();
        return static_cast<T*>(detail::allocate_huge_page_aligned(n * sizeof(T)));
    }
    void deallocate(T* p, std::size_t) noexcept { std::free(p); }
    template <class U>
    void construct(U* p) noexcept {
#if defined(PYRE_PLAIN_MALLOC)
        ::new (static_cast<void*>(p)) U();  // sanitizer builds: every value initialised
#else
        ::new (static_cast<void*>(p)) U;
#endif
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};
using LatticeData = std::vector<float, UninitialisedAllocator<float>>;

// The dense cache: channel c of voxel (x, y, z) at
// data[((z·ny + y)·nx + x)·channel_count + c]; channel 0 is σa (1/m), channels
// 1.. are emission (radiance per metre, one per RGB primary or wavelength).
// Voxel (x, y, z) is centred at world_origin + (x, y, z)·voxel_size_m. In a sparse
// medium it holds the box alone (data empty).
struct DenseLattice {
    int nx = 0, ny = 0, nz = 0;
    int channel_count = 0;
    double voxel_size_m = 0.0;
    Vec3 world_origin;  // centre of voxel (0, 0, 0)
    LatticeData data;  // resize() leaves it uninitialised; assign() to fill

    std::size_t voxel_index(int x, int y, int z) const {
        return (static_cast<std::size_t>(z) * ny + y) * nx + x;
    }
    const float* voxel(int x, int y, int z) const {
        return data.data() + voxel_index(x, y, z) * channel_count;
    }
};

// Per-brick maxima over the voxels a trilinear sample inside the brick can touch.
struct BrickMap {
    static constexpr int brick_voxels = 8;
    int bx = 0, by = 0, bz = 0;
    std::vector<float> max_sigma_a;  // per brick
    std::vector<std::uint8_t> emits;  // per brick: any emission channel non-zero
    std::size_t index(int x, int y, int z) const {
        return (static_cast<std::size_t>(z) * by + y) * bx + x;
    }
    bool empty(std::size_t b) const { return max_sigma_a[b] == 0.0f && emits[b] == 0; }
    bool none_empty = false;  // no brick is empty: no empty space to skip
};

// One interval of a ray where the medium has data, with its majorant (maximum σa).
struct RayExtent {
    double t0 = 0.0, t1 = 0.0;
    float max_sigma_a = 0.0f;
};

class GridMedium {
public:
    // Reads the grids of `path` named by `options` (grids_needed) with pyre's own VDB
    // decoder, without OpenVDB; grids on other lattices than the first (another voxel
    // size or offset) are resampled trilinearly onto its lattice. Only a file whose
    // header names a layout the decoder does not read (written to a stream, another file
    // format version) goes to `fallback`, which reads through OpenVDB (pyre::load_medium
    // in pyre/openvdb/grid_io.hpp passes one), and `fallback_reason` (when given) says
    // which; without a fallback it throws Error(InputFile) saying so. Everything else the
    // decoder does not read (value types other than float and vec3s, trees other than
    // 5-4-3, rotated or sheared maps) and any failed check is Error(InputFile) naming the
    // file, the grid and the reason, as is a required grid that is missing or mistyped.
    using Loader = GridMedium (*)(const std::string& path, const MediumOptions& options);
    static GridMedium load(const std::string& path, const MediumOptions& options,
                           Loader fallback = nullptr, std::string* fallback_reason = nullptr);
    // The medium builder both readers share.
    static GridMedium from_source(const detail::MediumSource& source, const MediumOptions& options);
    // The grids a reader reads for `options`, out of the file's grid names: the density
    // and the emission (rgb) or the band grids when all are there, else the temperature
    // (spectral). A VdbReadOptions::select for read_vdb.
    static std::vector<std::string> grids_needed(const MediumOptions& options,
                                                 const std::vector<std::string>& names_in_file);
    // A medium from an already filled lattice (tests, procedural volumes).
    // `layout` Sparse cuts it into bricks (Auto as for a file).
    static GridMedium from_lattice(DenseLattice lattice, std::vector<std::string> channel_names,
                                   std::string colour_space = "", MediumLayout layout = MediumLayout::Dense);

    MediumMode mode() const { return mode_; }
    // Dense or Sparse (never Auto).
    MediumLayout layout() const { return sparse_ ? MediumLayout::Sparse : MediumLayout::Dense; }
    // The sparse layout's bricks; nullptr for a dense medium.
    const detail::SparseLattice* sparse_lattice() const { return sparse_.get(); }
    // The memory that holds the voxels and their maxima.
    std::uint64_t stored_bytes() const;
    // World-space box of the medium: active voxels widened by ½ voxel.
    const Box& bounds() const { return bounds_; }
    double voxel_size_m() const { return lattice_.voxel_size_m; }
    // Δx chosen when the user gives none: ½ voxel.
    double auto_step_m() const { return 0.5 * lattice_.voxel_size_m; }
    // "sigma_a", then "emission.r/g/b" (rgb) or "emission_<nm>nm" (spectral).
    const std::vector<std::string>& channel_names() const { return channel_names_; }
    int channel_count() const { return lattice_.channel_count; }
    int emission_channel_count() const { return lattice_.channel_count - 1; }
    // -1 when there is no channel called `name`.
    int channel_index(const std::string& name) const;
    const SpectralBands& bands() const { return bands_; }  // spectral mode
    // Colour space of the rgb emission (file metadata); empty when the file does not say.
    const std::string& colour_space() const { return colour_space_; }
    // The OCIO config that colour space is one of (`pyre:ocio_config`: "pyre built-in
    // config" or a path) and its interchange roles there
    // (`pyre:emission_colour_space_roles`); empty when the file does not say.
    const std::string& colour_config() const { return colour_config_; }
    const std::string& colour_space_roles() const { return colour_space_roles_; }
    double sigma_a_per_density() const { return sigma_a_per_density_; }
    bool has_density() const { return has_density_; }
    // The file's `pyre:adapting_white_K` (the baker's chromatic adaptation), 0 when absent.
    double adapting_white_K() const { return adapting_white_K_; }
    // The simulation domain the file records (world metres, `pyre:domain_min_m` and
    // `pyre:domain_max_m`, vec3d, written by `pyre simulate`); empty for files without
    // it. It stays put from frame to frame, where bounds() follows the active voxels.
    const std::optional<Box>& domain_box() const { return domain_box_; }

    // All channels at world point p (channel_count floats): trilinear, clamp-to-edge
    // inside bounds(), zero outside.
    void sample(const Vec3& p_world, float* out) const;
    // Minimum and maximum of channel c over the lattice voxels whose trilinear support
    // overlaps the world box [lo, hi] (a bound on every sample inside it).
    void value_range(int channel, const Vec3& lo, const Vec3& hi, float* vmin, float* vmax) const;
    // Intervals of [t_min, t_max] along `ray` (unit direction) crossing non-empty bricks,
    // merged, each with its majorant. Outside them every sample is exactly zero.
    void ray_extents(const Ray& ray, double t_min, double t_max, std::vector<RayExtent>& out) const;

    // Every voxel the medium stores (dense: the whole box, z, y, x order; sparse: the
    // stored bricks' voxels, brick by brick; elsewhere every channel is zero), with its
    // channel_count() values.
    void for_each_voxel(const std::function<void(int x, int y, int z, const float* values)>& visit) const;

    // The box (nx, ny, nz, voxel size, origin, channel count) in both layouts; its data
    // only in the dense one.
    const DenseLattice& lattice() const { return lattice_; }
    const BrickMap& bricks() const { return bricks_; }
    // The memory the load held at its peak: the lattice and the temporaries it was
    // filled through (a temperature grid, the chemiluminescence's RGB), estimated from
    // the lattice's size before they were allocated.
    std::uint64_t load_peak_bytes() const { return load_peak_bytes_; }

private:
    void finish();  // bounds, brick map

    MediumMode mode_ = MediumMode::Rgb;
    DenseLattice lattice_;
    BrickMap bricks_;
    Box bounds_;
    std::vector<std::string> channel_names_;
    SpectralBands bands_;
    std::string colour_space_, colour_config_, colour_space_roles_;
    double sigma_a_per_density_ = 1.0;
    bool has_density_ = false;
    double adapting_white_K_ = 0.0;
    std::optional<Box> domain_box_;
    std::uint64_t load_peak_bytes_ = 0;
    std::shared_ptr<const detail::SparseLattice> sparse_;  // set in the sparse layout
};

// File metadata key of where a grid's voxels lie: absent or "centre" (OpenVDB's
// convention, pyre's own files: voxel i centred on index i of its transform), or
// "corner" (voxel i over [i, i + 1): files baked from Blender's own caches, placed as
// Blender places them).
inline constexpr const char* voxel_convention_key = "pyre:voxel_convention";

// File metadata keys of the simulation domain's corners (vec3d, world metres).
inline constexpr const char* domain_min_key = "pyre:domain_min_m";
inline constexpr const char* domain_max_key = "pyre:domain_max_m";

}  // namespace pyre
