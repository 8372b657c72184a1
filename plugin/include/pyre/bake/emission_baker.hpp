#pragma once
// The emission baker: temperature (K) and density grids → `emission` (vec3s),
// σa(x)·Le(T(x)) integrated against the CIE observer, chromatically adapted and in a
// chosen OCIO colour space, plus optional spectral band grids; and from a `fuel` level
// set the chemiluminescence of the reaction sheet → `emission_core` (vec3s, same space
// and units), its band contributions added to the band grids (docs/blue_core.md).
// In memory, so the simulator can bake frames without a round trip through files;
// `pyre bake` wraps it.
//
// What holds what, never counted twice: `emission` is black-body only,
// `emission_core` is the chemiluminescence only, the band grids hold both; an rgb
// renderer adds emission + emission_core, a spectral one reads the band grids alone.
//
// Conventions (docs/colour.md): physical units by default, emission in W·m⁻³·sr⁻¹
// (radiance per metre of path) times 2^exposure_EV, optionally normalised so that
// σa = 1/m at normalise_temperature_K has Y = 1. Never clamped or gamut-mapped.
#include "pyre/colour/chemiluminescence.hpp"
#include "pyre/colour/colour.hpp"
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/core/error.hpp"
#include "pyre/colour/spectrum.hpp"
#include "pyre/colour/temperature_table.hpp"

#include <openvdb/openvdb.h>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pyre {

// --adapt: none, a black body at a given temperature, or auto (one emission-weighted
// temperature for the whole sequence; see auto_adapting_temperature_K).
struct Adaptation {
    enum class Mode { None, Auto, Blackbody };
    Mode mode = Mode::Auto;
    double temperature_K = 0.0;  // Mode::Blackbody

    // Parses "auto", "none" or a temperature in kelvin (cutoff_K..max_K); throws
    // pyre::Error(InvalidArgument) naming `option`.
    static Adaptation parse(const std::string& text);
    std::string describe() const;
};

// What to do with NaN, ±Inf or negative temperatures (after scaling).
enum class InvalidTemperaturePolicy {
    Error,  // default: count them and fail, naming the grid and the counts
    Zero,   // count them, report, and bake them as no emission
};

// What bake() throws under InvalidTemperaturePolicy::Error: pyre::Error(Numerical),
// naming the source, the grid, the counts and the first voxel.
class InvalidTemperatures : public Error {
public:
    using Error::Error;
};

struct BakeSettings {
    std::string temperature_grid = "temperature";
    std::string density_grid = "density";
    bool density_required = false;       // true when the user named the density grid
    double temperature_scale = 1.0;      // kelvin per grid unit (Blender: 1000)
    double sigma_a_per_density_per_m = 1.0;  // σa = density × this (1/m)
    std::string colour_space;            // empty: the config's scene_linear
    Adaptation adaptation;
    double exposure_EV = 0.0;
    double normalise_temperature_K = 0.0;  // 0: physical units
    int bands = 0;                       // spectral band grids over 380–780 nm
    InvalidTemperaturePolicy invalid_temperatures = InvalidTemperaturePolicy::Error;
    // Chemiluminescence of the reaction sheet {fuel = 0} (docs/blue_core.md): total
    // radiance of the sheet seen along its normal, W·m⁻²·sr⁻¹ (0: no emission_core).
    double core_radiance_W_per_m2_sr = Chemiluminescence::default_sheet_radiance_W_per_m2_sr;
    std::string fuel_grid = "fuel";
    // ε of the smoothed delta, in voxels of the grid baked onto (the temperature's).
    double core_smoothing_voxels = 1.5;
};

// Counts and emission-weighted sums over one grid (or a whole sequence, by adding).
struct TemperatureSurvey {
    std::uint64_t active_voxels = 0;
    std::uint64_t nan_count = 0, inf_count = 0, negative_count = 0;
    double min_K = 0.0, max_K = 0.0;  // over finite values
    double weight_sum = 0.0;          // Σ σa·Y(T) (W·m⁻³·sr⁻¹, physical)
    double weighted_temperature_sum = 0.0;  // Σ σa·Y(T)·T

    // The first invalid voxel in the grid's leaf order (index coordinates), when any.
    std::optional<std::array<int, 3>> first_invalid_voxel;
    // Densities that are not finite or negative at the active temperature voxels (the
    // bake refuses them; so does the auto adaptation, naming them rather than its sums),
    // and the first in leaf order.
    std::uint64_t invalid_density_count = 0;
    std::optional<std::array<int, 3>> first_invalid_density;

    std::uint64_t invalid_count() const { return nan_count + inf_count + negative_count; }
    // Sums the counts; keeps this survey's first invalid voxel, else takes o's.
    TemperatureSurvey& operator+=(const TemperatureSurvey& o);
    // "3 NaN, 1 Inf, 2 negative of N active voxels".
    std::string describe_invalid() const;
    // "first at voxel (i, j, k)"; empty when no voxel is invalid.
    std::string describe_first_invalid() const;
};

// Scans temperature (× scale) and density: counts invalid values and sums
// Y-weighted temperatures (parallel over leaves). `density` may be null (σa = sigma_a_per_density).
TemperatureSurvey survey_temperature(const openvdb::FloatGrid& temperature,
                                     const openvdb::FloatGrid* density,
                                     double temperature_scale, double sigma_a_per_density_per_m);

// The auto adapting white: the emission-weighted (luminance-weighted) mean
// temperature Σ σa·Y(T)·T / Σ σa·Y(T), or nullopt when nothing emits.
std::optional<double> auto_adapting_temperature_K(const TemperatureSurvey& survey);

// The baked grids of one frame.
struct BakedEmission {
    openvdb::Vec3SGrid::Ptr emission;
    openvdb::Vec3SGrid::Ptr emission_core;  // null until add_core (and when no sheet emits)
    std::vector<openvdb::FloatGrid::Ptr> bands;
    TemperatureSurvey survey;  // active voxels and invalid counts only (no weights, no min/max)
};

// The per-voxel map, fixed once for a sequence: the temperature table, the folded
// XYZ→space matrix (adaptation included) and the brightness scale. Thread-safe.
class EmissionBaker {
public:
    // `adapting_temperature_K`: the resolved adapting white (nullopt: no adaptation);
    // for Mode::Auto the caller resolves it over the sequence first.
    EmissionBaker(const ColourPipeline& pipeline, const BakeSettings& settings,
                  std::optional<double> adapting_temperature_K);

    // Bakes one frame. `density` may be null (σa = sigma_a_per_density everywhere).
    // The output grids share the temperature grid's transform and active topology
    // (active tiles are voxelised). Throws pyre::Error(Numerical) on invalid
    // temperatures under InvalidTemperaturePolicy::Error (InvalidTemperatures), naming
    // `source`.
    BakedEmission bake(const openvdb::FloatGrid& temperature, const openvdb::FloatGrid* density,
                       double sigma_a_per_density_per_m, const std::string& source = "") const;

    // The reaction sheet's chemiluminescence, S·δ_ε(φ)|∇φ|·s(λ) with φ = `fuel` (m),
    // ε = core_smoothing_voxels voxels of `baked.emission`'s grid, S =
    // core_radiance_W_per_m2_sr: baked onto that grid's transform (φ resampled
    // trilinearly when the fuel grid's transform differs) into `baked.emission_core`
    // (same colour matrix, adaptation and scale as `emission`) and added to
    // `baked.bands`. ∫ emission_core dV = sheet area × S × colour, whatever the
    // resolution. Does nothing when S is 0. Throws pyre::Error(InputFile) naming
    // `source` and the grid when `fuel` is not a level set in metres of uniform voxels.
    void add_core(const openvdb::FloatGrid& fuel, BakedEmission& baked, const std::string& source = "") const;

    // The RGB (this bake's space, adaptation and scale) of unit total sheet radiance
    // times unit delta: emission_core = S·δ|∇φ| × this.
    const std::array<double, 3>& core_rgb_per_radiance() const { return core_rgb_per_radiance_; }
    const Chemiluminescence& core_spectrum() const { return core_spectrum_; }

    // pyre:* file metadata (config, colour space, adapting white, units, brightness
    // convention, pyre version) added to `metadata`.
    void annotate(openvdb::MetaMap& metadata) const;

    const RGBFromXYZ& rgb_from_xyz() const { return rgb_from_xyz_; }
    const std::string& colour_space() const { return rgb_from_xyz_.space; }
    // The multiplier on physical units: 2^EV / (normalisation Y, when set).
    double emission_scale() const { return emission_scale_; }
    std::optional<double> adapting_temperature_K() const { return adapting_temperature_K_; }
    std::string brightness_convention() const;
    const SpectralBands& bands() const { return bands_; }

private:
    // The bake's survey of `active_voxels`, with the invalid temperatures (when the
    // voxel pass counted any) classified as NaN, Inf and negative.
    TemperatureSurvey classify_faults(const openvdb::FloatGrid& temperature, std::uint64_t active_voxels,
                                      std::uint64_t invalid_temperatures) const;
    // The output grids on `tree`, with this bake's pyre:* metadata (colour space,
    // units, scale, adapting white; `name`: emission or emission_core).
    openvdb::Vec3SGrid::Ptr emission_grid(const std::string& name, openvdb::Vec3STree::Ptr tree,
                                          const openvdb::math::Transform& xf) const;
    openvdb::FloatGrid::Ptr band_grid(int band, openvdb::FloatTree::Ptr tree, const openvdb::math::Transform& xf) const;

    const TemperatureTable& xyz_table_;
    std::shared_ptr<const TemperatureTable> band_table_;
    SpectralBands bands_;
    RGBFromXYZ rgb_from_xyz_;
    BakeSettings settings_;
    std::optional<double> adapting_temperature_K_;
    double emission_scale_ = 1.0;
    std::string config_description_;
    std::string space_interchange_roles_;  // the emission space's interchange roles in the config
    const Chemiluminescence& core_spectrum_;
    std::array<double, 3> core_rgb_per_radiance_{};
    std::vector<double> core_band_fractions_;
};

}  // namespace pyre
