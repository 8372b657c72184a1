#include "pyre/bake/emission_baker.hpp"

#include "bake/reaction_sheet.hpp"
#include "colour/kirchhoff.hpp"

#include "pyre/core/error.hpp"
#include "pyre/core/invalid_parameter.hpp"
#include "pyre/core/version.hpp"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pyre {

using openvdb::Coord;
using openvdb::FloatGrid;
using openvdb::FloatTree;
using openvdb::Vec3SGrid;
using openvdb::Vec3STree;
using FloatLeaf = FloatTree::LeafNodeType;
using Vec3SLeaf = Vec3STree::LeafNodeType;
constexpr openvdb::Index leaf_voxels = FloatLeaf::SIZE;

// ---------------------------------------------------------------------------------------
// Adaptation

Adaptation Adaptation::parse(const std::string& text) {
    if (text == "auto") return {Mode::Auto, 0.0};
    if (text == "none") return {Mode::None, 0.0};
    char* end = nullptr;
    const double T = std::strtod(text.c_str(), &end);
    if (text.empty() || end == text.c_str() || *end != '\0' || !std::isfinite(T))
        throw InvalidParameter("BakeSettings::adaptation",
                               "'" + text + "' is not 'auto', 'none' or a temperature in kelvin");
    if (T < TemperatureTable::cutoff_K || T > TemperatureTable::max_K)
        throw InvalidParameter("BakeSettings::adaptation",
                               "adapting temperature " + text + " K is outside " +
                        std::to_string(static_cast<int>(TemperatureTable::cutoff_K)) + "-" +
                        std::to_string(static_cast<int>(TemperatureTable::max_K)) + " K");
    return {Mode::Blackbody, T};
}

std::string Adaptation::describe() const {
    switch (mode) {
        case Mode::None: return "none";
        case Mode::Auto: return "auto";
        case Mode::Blackbody: {
            std::ostringstream s;
            s << temperature_K << " K";
            return s.str();
        }
    }
    return "none";
}

// ---------------------------------------------------------------------------------------
// TemperatureSurvey

TemperatureSurvey& TemperatureSurvey::operator+=(const TemperatureSurvey& o) {
    if (o.active_voxels > 0 && o.min_K <= o.max_K) {
        const bool first = active_voxels == 0 || min_K > max_K;
        min_K = first ? o.min_K : std::min(min_K, o.min_K);
        max_K = first ? o.max_K : std::max(max_K, o.max_K);
    }
    active_voxels += o.active_voxels;
    nan_count += o.nan_count;
    inf_count += o.inf_count;
    negative_count += o.negative_count;
    weight_sum += o.weight_sum;
    weighted_temperature_sum += o.weighted_temperature_sum;
    if (!first_invalid_voxel) first_invalid_voxel = o.first_invalid_voxel;
    invalid_density_count += o.invalid_density_count;
    if (!first_invalid_density) first_invalid_density = o.first_invalid_density;
    return *this;
}

std::string TemperatureSurvey::describe_first_invalid() const {
    if (!first_invalid_voxel) return "";
    const auto& c = *first_invalid_voxel;
    return "first at voxel (" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " + std::to_string(c[2]) + ")";
}

std::string TemperatureSurvey::describe_invalid() const {
    std::ostringstream s;
    s << nan_count << " NaN, " << inf_count << " Inf, " << negative_count << " negative of "
      << active_voxels << " active voxels";
    return s.str();
}

std::optional<double> auto_adapting_temperature_K(const TemperatureSurvey& survey) {
    if (!(survey.weight_sum > 0.0)) return std::nullopt;
    return survey.weighted_temperature_sum / survey.weight_sum;
}

// ---------------------------------------------------------------------------------------
// Leaf traversal shared by the survey and the bake

namespace {

// Density values for the voxels of one temperature leaf: a leaf buffer, a constant
// (tile or background), or world-space trilinear samples when the grids' transforms differ.
class DensitySource {
public:
    DensitySource(const FloatGrid* density, const openvdb::math::Transform& temperature_xform)
        : density_(density),
          aligned_(density && density->transform() == temperature_xform),
          temperature_xform_(temperature_xform) {}

    struct Leaf {
        const float* values = nullptr;  // 512 values, or null: use `constant` / sampler
        float constant = 1.0f;
    };

    template <typename Accessor>
    Leaf leaf_at(const Coord& origin, Accessor& acc) const {
        Leaf l;
        if (!density_) return l;
        if (!aligned_) { l.constant = std::numeric_limits<float>::quiet_NaN(); return l; }
        if (const FloatLeaf* leaf = acc.probeConstLeaf(origin)) l.values = leaf->buffer().data();
        else l.constant = acc.getValue(origin);
        return l;
    }
    bool aligned() const { return !density_ || aligned_; }
    // World-space sample for the unaligned case.
    template <typename Sampler>
    float sample(const Coord& ijk, Sampler& sampler) const {
        return sampler.wsSample(temperature_xform_.indexToWorld(ijk));
    }
    const FloatGrid* grid() const { return density_; }

private:
    const FloatGrid* density_;
    bool aligned_;
    const openvdb::math::Transform& temperature_xform_;
};

using DensitySampler =
    openvdb::tools::GridSampler<FloatGrid::ConstAccessor, openvdb::tools::BoxSampler>;

// Classifies a scaled temperature: counts NaN/Inf/negative into `s` and returns the
// temperature to bake (0 for invalid values: no emission).
inline float screen(float T, TemperatureSurvey& s) {
    if (std::isnan(T)) { ++s.nan_count; return 0.0f; }
    if (std::isinf(T)) { ++s.inf_count; return 0.0f; }
    if (T < 0.0f) { ++s.negative_count; return 0.0f; }
    if (s.min_K > s.max_K) { s.min_K = s.max_K = T; }
    else { s.min_K = std::min(s.min_K, double(T)); s.max_K = std::max(s.max_K, double(T)); }
    return T;
}

TemperatureSurvey empty_survey() {
    TemperatureSurvey s;
    s.min_K = 1.0;
    s.max_K = 0.0;  // min > max: no finite value seen yet
    return s;
}

void finish_survey(TemperatureSurvey& s) {
    if (s.min_K > s.max_K) s.min_K = s.max_K = 0.0;
}

}  // namespace

TemperatureSurvey survey_temperature(const FloatGrid& temperature, const FloatGrid* density,
                                     double temperature_scale, double sigma_a_per_density_per_m) {
    const TemperatureTable& table = TemperatureTable::blackbody_xyz();
    // Active tiles are voxelised on a copy, so every active voxel is visited once.
    FloatTree::ConstPtr tree = temperature.treePtr();
    if (temperature.tree().activeTileCount() > 0) {
        auto copy = std::make_shared<FloatTree>(temperature.tree());
        copy->voxelizeActiveTiles();
        tree = copy;
    }
    openvdb::tree::LeafManager<const FloatTree> leaves(*tree);
    const DensitySource source(density, temperature.transform());
    const float scale = static_cast<float>(temperature_scale);
    const double sigma_per_density = sigma_a_per_density_per_m;
    TemperatureSurvey total = empty_survey();
    const long n = static_cast<long>(leaves.leafCount());
    // The first invalid voxel, as (leaf, offset): the least over threads, so the same
    // voxel whatever the thread count.
    std::pair<long, openvdb::Index> first_invalid{n, 0}, first_bad_density{n, 0};
    // The weights summed per leaf, then over the leaves in their order: the same sums
    // whatever the thread count and schedule (a bake of one file is reproducible).
    std::vector<double> leaf_w(static_cast<std::size_t>(n), 0.0), leaf_wt(static_cast<std::size_t>(n), 0.0);
#pragma omp parallel
    {
        TemperatureSurvey local = empty_survey();
        std::pair<long, openvdb::Index> local_first_invalid{n, 0}, local_first_bad_density{n, 0};
        std::unique_ptr<FloatGrid::ConstAccessor> dacc;
        std::unique_ptr<DensitySampler> sampler;
        if (density) {
            dacc = std::make_unique<FloatGrid::ConstAccessor>(density->getConstAccessor());
            sampler = std::make_unique<DensitySampler>(*dacc, density->transform());
        }
#pragma omp for schedule(dynamic, 16)
        for (long i = 0; i < n; ++i) {
            const FloatLeaf& leaf = leaves.leaf(static_cast<size_t>(i));
            DensitySource::Leaf d;
            if (density) d = source.leaf_at(leaf.origin(), *dacc);
            const float* t = leaf.buffer().data();
            double wsum = 0.0, wtsum = 0.0;
            for (auto it = leaf.getValueMask().beginOn(); it; ++it) {
                const openvdb::Index k = it.pos();
                ++local.active_voxels;
                const std::uint64_t invalid_before = local.invalid_count();
                const float T = screen(t[k] * scale, local);
                if (local.invalid_count() != invalid_before && i < local_first_invalid.first)
                    local_first_invalid = {i, k};
                float rho = d.values ? d.values[k] : d.constant;
                if (density && std::isnan(rho) && !source.aligned())
                    rho = source.sample(leaf.offsetToGlobalCoord(k), *sampler);
                if (!(std::isfinite(rho) && rho >= 0.0f)) {
                    ++local.invalid_density_count;
                    if (i < local_first_bad_density.first) local_first_bad_density = {i, k};
                }
                float xyz[3];
                table.lookup(T, xyz);
                const double w = double(rho) * sigma_per_density * double(xyz[1]);
                wsum += w;
                wtsum += w * double(T);
            }
            leaf_w[static_cast<std::size_t>(i)] = wsum;
            leaf_wt[static_cast<std::size_t>(i)] = wtsum;
        }
#pragma omp critical(pyre_survey_reduce)
        {
            total += local;
            first_invalid = std::min(first_invalid, local_first_invalid);
            first_bad_density = std::min(first_bad_density, local_first_bad_density);
        }
    }
    for (std::size_t i = 0; i < leaf_w.size(); ++i) {
        total.weight_sum += leaf_w[i];
        total.weighted_temperature_sum += leaf_wt[i];
    }
    if (first_invalid.first < n) {
        const Coord c = leaves.leaf(static_cast<size_t>(first_invalid.first)).offsetToGlobalCoord(first_invalid.second);
        total.first_invalid_voxel = std::array<int, 3>{c.x(), c.y(), c.z()};
    }
    if (first_bad_density.first < n) {
        const Coord c =
            leaves.leaf(static_cast<size_t>(first_bad_density.first)).offsetToGlobalCoord(first_bad_density.second);
        total.first_invalid_density = std::array<int, 3>{c.x(), c.y(), c.z()};
    }
    finish_survey(total);
    return total;
}

// ---------------------------------------------------------------------------------------
// EmissionBaker

EmissionBaker::EmissionBaker(const ColourPipeline& pipeline, const BakeSettings& settings,
                             std::optional<double> adapting_temperature_K)
    : xyz_table_(TemperatureTable::blackbody_xyz()),
      settings_(settings),
      adapting_temperature_K_(adapting_temperature_K),
      config_description_(pipeline.description()),
      core_spectrum_(Chemiluminescence::methane_air_stoichiometric()) {
    if (!(std::fabs(settings.exposure_EV) <= 64.0))
        throw InvalidParameter("BakeSettings::exposure_EV", "must lie in -64..64 EV (2^64 already overflows "
                                                            "physical emission in 32-bit floats)");
    if (!(settings.temperature_scale > 0.0) || !std::isfinite(settings.temperature_scale))
        throw InvalidParameter("BakeSettings::temperature_scale", "must be > 0");
    if (!(settings.sigma_a_per_density_per_m >= 0.0) || !std::isfinite(settings.sigma_a_per_density_per_m))
        throw InvalidParameter("BakeSettings::sigma_a_per_density_per_m", "must be >= 0 (1/m)");
    if (settings.bands < 0 || settings.bands > 400)
        throw InvalidParameter("BakeSettings::bands", "must be 0-400 (380-780 nm, >= 1 nm per band)");
    if (settings.normalise_temperature_K != 0.0 &&
        (settings.normalise_temperature_K < TemperatureTable::cutoff_K ||
         settings.normalise_temperature_K > TemperatureTable::max_K))
        throw InvalidParameter("BakeSettings::normalise_temperature_K", "must lie in 500-40000 K");
    if (!(settings.core_radiance_W_per_m2_sr >= 0.0) || !std::isfinite(settings.core_radiance_W_per_m2_sr))
        throw InvalidParameter("BakeSettings::core_radiance_W_per_m2_sr", "must be a finite number >= 0 (W m^-2 sr^-1)");
    if (!(settings.core_smoothing_voxels >= 0.5 && settings.core_smoothing_voxels <= 8.0))
        throw InvalidParameter("BakeSettings::core_smoothing_voxels", "must lie in 0.5-8 voxels");

    const std::string space =
        settings.colour_space.empty() ? pipeline.scene_linear_space() : settings.colour_space;
    std::optional<XYZ> white;
    if (adapting_temperature_K) white = blackbody_xyz(*adapting_temperature_K);
    rgb_from_xyz_ = pipeline.rgb_from_xyz(space, white);
    if (settings_.colour_space.empty()) settings_.colour_space = rgb_from_xyz_.space;
    space_interchange_roles_ = pipeline.interchange_roles_of(rgb_from_xyz_.space);

    emission_scale_ = std::exp2(settings.exposure_EV);
    if (settings.normalise_temperature_K > 0.0)
        emission_scale_ /= blackbody_xyz(settings.normalise_temperature_K).Y;

    if (settings.bands > 0) {
        bands_.count = settings.bands;
        band_table_ = std::make_shared<const TemperatureTable>(TemperatureTable::blackbody_bands(bands_));
        core_band_fractions_ = core_spectrum_.band_fractions(bands_);
    }
    // The chemiluminescence through the same chain as the black body: the observer
    // integral of its normalised spectrum, the folded matrix (adaptation included)
    // and the brightness scale.
    const RGB core = rgb_from_xyz_(core_spectrum_.xyz_per_unit_radiance());
    core_rgb_per_radiance_ = {core.r * emission_scale_, core.g * emission_scale_, core.b * emission_scale_};
}

std::string EmissionBaker::brightness_convention() const {
    std::ostringstream s;
    s.precision(10);
    s << "emission = sigma_a * XYZ-integrated black-body radiance (W m^-3 sr^-1) * scale " << emission_scale_
      << " (2^" << settings_.exposure_EV << " EV";
    if (settings_.normalise_temperature_K > 0.0)
        s << " / Y(" << settings_.normalise_temperature_K << " K black body): sigma_a = 1/m at "
          << settings_.normalise_temperature_K << " K has Y = 1";
    else
        s << ", physical units";
    s << ")";
    return s.str();
}

namespace {

openvdb::Vec3STree::Ptr vec3_topology(const FloatTree& t) {
    auto tree = std::make_shared<Vec3STree>(t, openvdb::Vec3s(0.0f), openvdb::TopologyCopy());
    if (tree->activeTileCount() > 0) tree->voxelizeActiveTiles();
    return tree;
}

FloatTree::Ptr float_topology(const FloatTree& t) {
    auto tree = std::make_shared<FloatTree>(t, 0.0f, openvdb::TopologyCopy());
    if (tree->activeTileCount() > 0) tree->voxelizeActiveTiles();
    return tree;
}

// A voxel of the output: (leaf index, offset in the leaf); the lowest is reported first.
using VoxelAt = std::pair<long, openvdb::Index>;

// What one pass over the leaves found wrong: temperatures that are not finite and >= 0
// (baked as no emission), densities that are not (the bake fails) and emission that
// overflows float (a finite but huge density or scale); each counted, its first voxel
// kept for the message.
struct VoxelFaults {
    std::uint64_t temperatures = 0, densities = 0, emissions = 0;
    VoxelAt first_temperature, first_density, first_emission;
    explicit VoxelFaults(long leaf_count)
        : first_temperature{leaf_count, 0}, first_density{leaf_count, 0}, first_emission{leaf_count, 0} {}
    void add(const VoxelFaults& o) {
        temperatures += o.temperatures;
        densities += o.densities;
        emissions += o.emissions;
        first_temperature = std::min(first_temperature, o.first_temperature);
        first_density = std::min(first_density, o.first_density);
        first_emission = std::min(first_emission, o.first_emission);
    }
};

// The inputs of the voxel pass: the whole chain folded into one matrix, colour matrix
// (adaptation included) x brightness scale x sigma_a per unit density (`M`), and the
// same scale for the band integrals (`band_k`).
struct VoxelPass {
    const FloatGrid& temperature;
    const FloatGrid* density;
    const DensitySource& source;
    float temperature_scale;
    float M[9];
    float band_k;
    const TemperatureTable& xyz_table;
    const TemperatureTable* band_table;  // null: no bands
    int bands;
};

struct VoxelPassResult {
    std::uint64_t active_voxels = 0;
    VoxelFaults faults;
};

// Bakes every active voxel of `leaves` (the emission tree) and of `band_trees` (same
// topology): T screened, looked up in the tables, through the folded matrix.
VoxelPassResult bake_voxels(const VoxelPass& in, openvdb::tree::LeafManager<Vec3STree>& leaves,
                            const std::vector<FloatTree::Ptr>& band_trees) {
    const long n = static_cast<long>(leaves.leafCount());
    const int nb = in.bands;
    const float* M = in.M;
    const bool density_aligned = in.source.aligned();
    VoxelPassResult total{0, VoxelFaults(n)};
#pragma omp parallel
    {
        std::uint64_t local_active = 0;
        VoxelFaults local(n);
        auto tacc = in.temperature.getConstAccessor();
        std::unique_ptr<FloatGrid::ConstAccessor> dacc;
        std::unique_ptr<DensitySampler> sampler;
        if (in.density) {
            dacc = std::make_unique<FloatGrid::ConstAccessor>(in.density->getConstAccessor());
            sampler = std::make_unique<DensitySampler>(*dacc, in.density->transform());
        }
        std::vector<float*> band_out(static_cast<size_t>(nb));
        std::vector<float> spectrum(static_cast<size_t>(nb));
        float tile_values[leaf_voxels];
#pragma omp for schedule(dynamic, 16)
        for (long i = 0; i < n; ++i) {
            Vec3SLeaf& leaf = leaves.leaf(static_cast<size_t>(i));
            const Coord origin = leaf.origin();
            const float* t;
            if (const FloatLeaf* tleaf = tacc.probeConstLeaf(origin)) {
                t = tleaf->buffer().data();
            } else {  // a voxelised active tile of the temperature grid
                std::fill(tile_values, tile_values + leaf_voxels, tacc.getValue(origin));
                t = tile_values;
            }
            DensitySource::Leaf d;
            if (in.density) d = in.source.leaf_at(origin, *dacc);
            for (int b = 0; b < nb; ++b)
                band_out[static_cast<size_t>(b)] =
                    band_trees[static_cast<size_t>(b)]->probeLeaf(origin)->buffer().data();
            openvdb::Vec3s* e = leaf.buffer().data();
            // One voxel: screen T (NaN, +-Inf and negative fail both comparisons and
            // bake as no emission, counted), table lookup, one folded matrix.
            const auto voxel = [&](openvdb::Index v) {
                float T = t[v] * in.temperature_scale;
                const bool ok = T >= 0.0f && T <= std::numeric_limits<float>::max();
                if (!ok) {
                    ++local.temperatures;
                    local.first_temperature = std::min(local.first_temperature, std::make_pair(i, v));
                }
                T = ok ? T : 0.0f;
                float rho = d.values ? d.values[v] : d.constant;
                if (!density_aligned) rho = in.source.sample(leaf.offsetToGlobalCoord(v), *sampler);
                if (!(rho >= 0.0f && rho <= std::numeric_limits<float>::max())) {
                    ++local.densities;
                    local.first_density = std::min(local.first_density, std::make_pair(i, v));
                }
                float xyz[3];
                kirchhoff_emission(in.xyz_table, T, rho, xyz);
                e[v] = openvdb::Vec3s(M[0] * xyz[0] + M[1] * xyz[1] + M[2] * xyz[2],
                                      M[3] * xyz[0] + M[4] * xyz[1] + M[5] * xyz[2],
                                      M[6] * xyz[0] + M[7] * xyz[1] + M[8] * xyz[2]);
                if (!(std::isfinite(e[v][0]) && std::isfinite(e[v][1]) && std::isfinite(e[v][2]))) {
                    ++local.emissions;
                    local.first_emission = std::min(local.first_emission, std::make_pair(i, v));
                }
                if (nb > 0) {
                    kirchhoff_emission(*in.band_table, T, rho * in.band_k, spectrum.data());
                    for (int b = 0; b < nb; ++b) band_out[static_cast<size_t>(b)][v] = spectrum[static_cast<size_t>(b)];
                }
            };
            const auto& mask = leaf.getValueMask();
            if (mask.isOn()) {
                for (openvdb::Index v = 0; v < leaf_voxels; ++v) voxel(v);
                local_active += leaf_voxels;
            } else {
                for (auto it = mask.beginOn(); it; ++it) voxel(it.pos());
                local_active += mask.countOn();
            }
        }
#pragma omp critical(pyre_bake_reduce)
        {
            total.active_voxels += local_active;
            total.faults.add(local);
        }
    }
    return total;
}

}  // namespace

TemperatureSurvey EmissionBaker::classify_faults(const FloatGrid& temperature, std::uint64_t active_voxels,
                                                 std::uint64_t invalid_temperatures) const {
    TemperatureSurvey survey;
    survey.active_voxels = active_voxels;
    if (invalid_temperatures > 0) {
        // Some voxels failed the screen (rare): count NaN, Inf and negative separately.
        const TemperatureSurvey s = survey_temperature(temperature, nullptr, settings_.temperature_scale, 1.0);
        survey.nan_count = s.nan_count;
        survey.inf_count = s.inf_count;
        survey.negative_count = s.negative_count;
    }
    return survey;
}

Vec3SGrid::Ptr EmissionBaker::emission_grid(const std::string& name, Vec3STree::Ptr tree,
                                            const openvdb::math::Transform& xf) const {
    auto grid = Vec3SGrid::create(tree);
    grid->setName(name);
    grid->setTransform(xf.copy());
    grid->setGridClass(openvdb::GRID_UNKNOWN);
    grid->setSaveFloatAsHalf(false);
    grid->insertMeta("pyre:colour_space", openvdb::StringMetadata(rgb_from_xyz_.space));
    grid->insertMeta("pyre:units", openvdb::StringMetadata("W m^-3 sr^-1 x pyre:emission_scale"));
    grid->insertMeta("pyre:emission_scale", openvdb::DoubleMetadata(emission_scale_));
    grid->insertMeta("pyre:adapting_white_K", openvdb::DoubleMetadata(adapting_temperature_K_.value_or(0.0)));
    return grid;
}

FloatGrid::Ptr EmissionBaker::band_grid(int b, FloatTree::Ptr tree, const openvdb::math::Transform& xf) const {
    auto g = FloatGrid::create(tree);
    g->setName(bands_.grid_names()[static_cast<size_t>(b)]);
    g->setTransform(xf.copy());
    g->setSaveFloatAsHalf(false);
    g->insertMeta("pyre:band_lower_nm", openvdb::DoubleMetadata(bands_.lower_nm(b)));
    g->insertMeta("pyre:band_upper_nm", openvdb::DoubleMetadata(bands_.upper_nm(b)));
    g->insertMeta("pyre:band_centre_nm", openvdb::DoubleMetadata(bands_.centre_nm(b)));
    g->insertMeta("pyre:units", openvdb::StringMetadata("W m^-3 sr^-1 (band integral of sigma_a L_lambda, unadapted) "
                                                        "x pyre:emission_scale"));
    g->insertMeta("pyre:emission_scale", openvdb::DoubleMetadata(emission_scale_));
    return g;
}

BakedEmission EmissionBaker::bake(const FloatGrid& temperature, const FloatGrid* density,
                                  double sigma_a_per_density_per_m, const std::string& source_name) const {
    // Output trees with the temperature's active topology.
    auto tree = vec3_topology(temperature.tree());
    std::vector<FloatTree::Ptr> band_trees;
    for (int b = 0; b < bands_.count; ++b) band_trees.push_back(float_topology(temperature.tree()));
    openvdb::tree::LeafManager<Vec3STree> leaves(*tree);

    const DensitySource source(density, temperature.transform());
    const double k = emission_scale_ * sigma_a_per_density_per_m;
    VoxelPass pass{temperature, density, source, static_cast<float>(settings_.temperature_scale), {},
                   static_cast<float>(k), xyz_table_, band_table_.get(), bands_.count};
    for (int i = 0; i < 9; ++i) pass.M[i] = static_cast<float>(rgb_from_xyz_.matrix.m[static_cast<size_t>(i)] * k);
    const VoxelPassResult result = bake_voxels(pass, leaves, band_trees);

    // Faults: a bad density or an overflow fails the bake; bad temperatures fail it
    // under InvalidTemperaturePolicy::Error.
    BakedEmission out;
    out.survey = classify_faults(temperature, result.active_voxels, result.faults.temperatures);
    const VoxelFaults& f = result.faults;
    const std::string file = source_name.empty() ? std::string() : source_name + ": ";
    const auto where = [&](const VoxelAt& at) {
        const Coord c = leaves.leaf(static_cast<size_t>(at.first)).offsetToGlobalCoord(at.second);
        return "first at voxel (" + std::to_string(c.x()) + ", " + std::to_string(c.y()) + ", " +
               std::to_string(c.z()) + ")";
    };
    if (f.densities > 0)
        throw Error(ErrorKind::Numerical, file + "grid '" + settings_.density_grid + "' holds " +
                                              std::to_string(f.densities) + " non-finite or negative densities of " +
                                              std::to_string(out.survey.active_voxels) + " active voxels (" +
                                              where(f.first_density) + ")");
    if (out.survey.invalid_count() > 0 && settings_.invalid_temperatures == InvalidTemperaturePolicy::Error)
        throw InvalidTemperatures(ErrorKind::Numerical, file + "grid '" + settings_.temperature_grid +
                                                            "' has invalid temperatures (" +
                                                            out.survey.describe_invalid() + ", " +
                                                            where(f.first_temperature) + ")");
    if (f.emissions > 0)
        throw Error(ErrorKind::Numerical, file + "the baked emission overflows 32-bit floats in " +
                                              std::to_string(f.emissions) + " voxels (" + where(f.first_emission) +
                                              "): density x sigma_a per density x the exposure scale is too large");

    out.emission = emission_grid("emission", tree, temperature.transform());
    for (int b = 0; b < bands_.count; ++b)
        out.bands.push_back(band_grid(b, band_trees[static_cast<size_t>(b)], temperature.transform()));
    return out;
}

// ---------------------------------------------------------------------------------------
// The reaction sheet's chemiluminescence

using detail::add_sheet_to_bands;
using detail::sheet_candidates;
using detail::sheet_emission;
using detail::SheetEmission;

void EmissionBaker::add_core(const FloatGrid& fuel, BakedEmission& baked, const std::string& source_name) const {
    const double S = settings_.core_radiance_W_per_m2_sr;
    if (!(S > 0.0) || !baked.emission) return;
    const std::string where =
        (source_name.empty() ? std::string() : source_name + ": ") + "grid '" + settings_.fuel_grid + "'";
    const openvdb::math::Transform& xf = baked.emission->transform();
    if (!fuel.transform().hasUniformScale())
        throw Error(ErrorKind::InputFile, where + ": the fuel level set needs cubic voxels");
    if (!xf.hasUniformScale())  // the emission is on the temperature grid's transform
        throw Error(ErrorKind::InputFile, (source_name.empty() ? std::string() : source_name + ": ") + "grid '" +
                                              settings_.temperature_grid +
                                              "' has non-cubic voxels: the blue core is baked on cubic voxels only");
    if (!baked.bands.empty() && core_band_fractions_.size() != baked.bands.size())
        throw std::logic_error("EmissionBaker::add_core: the baked band grids are not this baker's");
    const double eps = settings_.core_smoothing_voxels * xf.voxelSize()[0];
    const float c_rgb[3] = {static_cast<float>(core_rgb_per_radiance_[0]), static_cast<float>(core_rgb_per_radiance_[1]),
                            static_cast<float>(core_rgb_per_radiance_[2])};
    // The largest factor a band grid adds w with: w times it must stay a float.
    double band_k_max = 0.0;
    for (double f : core_band_fractions_) band_k_max = std::max(band_k_max, emission_scale_ * f);

    const SheetEmission sheet =
        sheet_emission(fuel, sheet_candidates(fuel, xf, eps, where), xf, eps, S, c_rgb, band_k_max, where);
    add_sheet_to_bands(*sheet.weight, core_band_fractions_, emission_scale_, baked.bands);

    auto grid = emission_grid("emission_core", sheet.rgb, xf);
    grid->insertMeta("pyre:content", openvdb::StringMetadata(
                                         "chemiluminescence of the reaction sheet {fuel = 0}: S delta_eps(fuel) "
                                         "|grad fuel| x colour of the spectrum (not in `emission`; included in "
                                         "the emission_<nm>nm band grids)"));
    grid->insertMeta("pyre:core_spectrum", openvdb::StringMetadata(core_spectrum_.description()));
    grid->insertMeta("pyre:core_sheet_radiance_W_m2_sr", openvdb::DoubleMetadata(S));
    grid->insertMeta("pyre:core_smoothing_voxels", openvdb::DoubleMetadata(settings_.core_smoothing_voxels));
    grid->insertMeta("pyre:fuel_grid", openvdb::StringMetadata(settings_.fuel_grid));
    // emission_core = w × this, w = S·δ|∇φ| unscaled: lets a renderer recover w.
    grid->insertMeta("pyre:core_rgb_per_radiance_r", openvdb::DoubleMetadata(core_rgb_per_radiance_[0]));
    grid->insertMeta("pyre:core_rgb_per_radiance_g", openvdb::DoubleMetadata(core_rgb_per_radiance_[1]));
    grid->insertMeta("pyre:core_rgb_per_radiance_b", openvdb::DoubleMetadata(core_rgb_per_radiance_[2]));
    baked.emission_core = grid;
}

void EmissionBaker::annotate(openvdb::MetaMap& m) const {
    const auto put = [&m](const char* key, const std::string& value) {
        m.removeMeta(key);
        m.insertMeta(key, openvdb::StringMetadata(value));
    };
    const auto put_d = [&m](const char* key, double value) {
        m.removeMeta(key);
        m.insertMeta(key, openvdb::DoubleMetadata(value));
    };
    put("pyre:version", version_string());
    put("pyre:ocio_config", config_description_);
    put("pyre:emission_colour_space", rgb_from_xyz_.space);
    // A renderer with another config finds the same colour by these roles when it cannot
    // read pyre:ocio_config.
    put("pyre:emission_colour_space_roles", space_interchange_roles_);
    put("pyre:emission_units", "W m^-3 sr^-1 (radiance per metre of path) x pyre:emission_scale");
    put("pyre:brightness_convention", brightness_convention());
    put_d("pyre:emission_scale", emission_scale_);
    put_d("pyre:exposure_EV", settings_.exposure_EV);
    put_d("pyre:normalise_temperature_K", settings_.normalise_temperature_K);
    put("pyre:adaptation", settings_.adaptation.describe());
    if (adapting_temperature_K_) {
        const Chromaticity xy = chromaticity(blackbody_xyz(*adapting_temperature_K_));
        std::ostringstream s;
        s.precision(7);
        s << "black body " << *adapting_temperature_K_ << " K, xy " << xy.x << " " << xy.y
          << " -> D65 (CAT02 von Kries, equal luminance)";
        put("pyre:adapting_white", s.str());
        put_d("pyre:adapting_white_K", *adapting_temperature_K_);
    } else {
        put("pyre:adapting_white", "none (no chromatic adaptation)");
        put_d("pyre:adapting_white_K", 0.0);
    }
    put_d("pyre:temperature_cutoff_K", TemperatureTable::cutoff_K);
    put_d("pyre:temperature_scale", settings_.temperature_scale);
    put_d("pyre:sigma_a_per_density", settings_.sigma_a_per_density_per_m);
    put("pyre:temperature_grid", settings_.temperature_grid);
    m.removeMeta("pyre:emission_bands");
    m.insertMeta("pyre:emission_bands", openvdb::Int32Metadata(bands_.count));
    if (bands_.count > 0) {
        std::ostringstream s;
        s << bands_.count << " equal bands " << bands_.lambda_min_nm << "-" << bands_.lambda_max_nm
          << " nm, " << bands_.width_nm() << " nm wide";
        put("pyre:emission_band_layout", s.str());
    }
    put_d("pyre:core_sheet_radiance_W_m2_sr", settings_.core_radiance_W_per_m2_sr);
    put("pyre:core_spectrum", core_spectrum_.description());
    put("pyre:emission_layout",
        "emission: black-body only; emission_core: chemiluminescence of the reaction sheet only; "
        "emission_<nm>nm band grids: both; rgb renderers add emission + emission_core, spectral "
        "renderers read the band grids alone");
}

}  // namespace pyre
