// `pyre bake IN -o OUT [options]`: the standalone emission baker. Reads temperature
// (K) and density from any VDB, adds `emission` (vec3s, colour-managed black-body
// emission) and optional spectral band grids, keeps every input grid and its
// metadata, writes atomically. Frames in parallel when there are enough of them,
// voxels in parallel within a frame otherwise.
#include "cli_support/blackbody_strip.hpp"
#include "cli/commands.hpp"
#include "cli/farm_options.hpp"
#include "cli/number_checks.hpp"
#include "cli_support/frames.hpp"
#include "cli_support/image_io.hpp"
#include "procedural/procedural_fire.hpp"
#include "cli_support/progress.hpp"
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/colour/temperature_table.hpp"
#include "pyre/bake/emission_baker.hpp"
#include "pyre/core/error.hpp"
#include "pyre/core/version.hpp"
#include "pyre/medium/grid_medium.hpp"
#include "pyre/openvdb/grid_io.hpp"

#include <fmt/format.h>
#include <openvdb/tools/Count.h>
#include <omp.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>

namespace fs = std::filesystem;

namespace pyre::cli {
namespace {

struct BakeOptions {
    std::string input, output, frames;
    std::string temperature_grid = "temperature";
    std::string density_grid;  // empty: "density" when present
    double temperature_scale = 1.0;
    double sigma_a_per_density = -1.0;  // < 0: the file's pyre:sigma_a_per_density, else 1
    std::string colour_space;
    std::string adapt = "auto";
    double exposure_EV = 0.0;
    std::optional<double> normalise_K;  // none: physical units
    int bands = 0;
    std::string invalid = "error";
    std::string preview_strip;  // PNG of black-body colours, empty: none
    double core_radiance = Chemiluminescence::default_sheet_radiance_W_per_m2_sr;
    std::string fuel_grid;  // empty: "fuel" when present
    FarmTaskOptions farm;
};

constexpr const char* sigma_meta_key = "pyre:sigma_a_per_density";

// One frame's inputs, read and checked.
struct FrameInput {
    VdbFile file;
    openvdb::FloatGrid::Ptr temperature;
    openvdb::FloatGrid::Ptr density;  // may be null
    openvdb::FloatGrid::Ptr fuel;     // the level set of the blue core, may be null
    double sigma_a_per_density = 1.0;
    std::uint64_t peak_bytes = 0;  // the estimated peak of baking it (bake_memory_bytes)
};

// What baking a temperature grid of `active_voxels` allocates beyond the file as read:
// its active tiles voxelised (4 bytes a voxel), then per active voxel the emission
// (vec3s), emission_core (vec3s, when the core is baked) and the band grids, with
// OpenVDB's leaf overhead (about 5 %).
std::uint64_t bake_memory_bytes(std::uint64_t active_voxels, bool core, int bands) {
    const std::uint64_t per_voxel = 4 + 12 + (core ? 12 : 0) + 4 * std::uint64_t(std::max(0, bands));
    return active_voxels * per_voxel * 21 / 20;
}

// The process itself before any file: its libraries and the OCIO config (measured).
constexpr std::uint64_t kBakeProcessBytes = std::uint64_t(56) << 20;

// A Blender Mantaflow cache (fluid_data_####.vdb): its grid set; it has no metadata.
bool is_mantaflow_cache(const VdbFile& file) {
    return file.has_grid("flame") && file.has_grid("shadow") && file.has_grid("density");
}

// Refuses a temperature grid whose values cannot be kelvin: no fire peaks at 10 K or
// less, so such a grid is normalised (Blender's Mantaflow caches store T / 1000 K) and
// would bake to a black frame.
void require_kelvin(const VdbFile& file, const std::string& name, const openvdb::FloatGrid& temperature,
                    double scale) {
    if (temperature.activeVoxelCount() == 0) return;
    const double peak_K = double(openvdb::tools::minMax(temperature.tree()).max()) * scale;
    if (!(peak_K <= 10.0)) return;
    const bool mantaflow = is_mantaflow_cache(file);
    throw Error(ErrorKind::InputFile,
                fmt::format("{}: grid '{}' peaks at {:.3g} K{}: no fire is that cold, so its values are not kelvin "
                            "and nothing would glow; {}",
                            file.path, name, peak_K, scale != 1.0 ? fmt::format(" (after --temperature-scale {})", scale) : "",
                            mantaflow ? "this looks like a Blender Mantaflow cache (grids 'density', 'flame', 'shadow'), "
                                        "which stores temperature / 1000 K: use --temperature-scale 1000"
                                      : "--temperature-scale converts them (1000 for values in thousands of kelvin)"));
}

// Reads a frame's grids and checks, before any tile is voxelised, that baking
// `frames_at_once` such frames side by side fits in `limit`.
FrameInput read_frame(const std::string& path, const BakeOptions& o, const MemoryLimit& limit, int frames_at_once) {
    FrameInput in;
    if (path == procedural_fire_input) {
        ProceduralFire fire = make_procedural_fire();
        in.file.path = path;
        in.file.grids = {fire.temperature, fire.density};
        in.file.metadata = std::make_shared<openvdb::MetaMap>(fire.metadata);
    } else {
        in.file = read_vdb(path);
    }
    if (!in.file.find(o.temperature_grid))
        throw Error(ErrorKind::InputFile,
                    fmt::format("{}: no temperature grid '{}' (--temperature-grid); the file has {}",
                                path, o.temperature_grid, in.file.describe_grids()));
    in.temperature = require_float_grid(in.file, o.temperature_grid);
    require_kelvin(in.file, o.temperature_grid, *in.temperature, o.temperature_scale);
    const std::string density_name = o.density_grid.empty() ? "density" : o.density_grid;
    if (!o.density_grid.empty() || in.file.find(density_name)) {
        in.density = require_float_grid(in.file, density_name);
        // Signed distances, negative inside: σa would be negative there.
        if (in.density->getGridClass() == openvdb::GRID_LEVEL_SET)
            throw Error(ErrorKind::InputFile,
                        fmt::format("{}: grid '{}' is a level set (class 'level set': signed distances, negative "
                                    "inside), not a density; convert it to a fog volume first (OpenVDB's "
                                    "tools::sdfToFogVolume) or name the density grid (--density-grid)",
                                    path, density_name));
    }
    const std::string fuel_name = o.fuel_grid.empty() ? "fuel" : o.fuel_grid;
    if (!o.fuel_grid.empty() && !in.file.find(fuel_name))
        throw Error(ErrorKind::InputFile,
                    fmt::format("{}: no fuel level set '{}' (--fuel-grid); the file has {}", path, fuel_name,
                                in.file.describe_grids()));
    if (o.core_radiance > 0.0 && in.file.find(fuel_name)) in.fuel = require_float_grid(in.file, fuel_name);
    // Before any tile is voxelised: a few bytes of file can hold one active 1024^3 tile.
    // The limit was read before the first frame: the process and the grids read since
    // count against it too.
    const std::uint64_t voxels = in.temperature->activeVoxelCount();
    std::uint64_t grid_bytes = 0;
    for (const auto& g : in.file.grids) grid_bytes += g->memUsage();
    const std::uint64_t frame_bytes = grid_bytes + bake_memory_bytes(voxels, bool(in.fuel), o.bands);
    in.peak_bytes = kBakeProcessBytes + std::uint64_t(frames_at_once) * frame_bytes;
    require_memory(fmt::format("{}: baking grid '{}' ({} active voxels{})", path, o.temperature_grid, voxels,
                               frames_at_once > 1 ? fmt::format(", {} frames at once", frames_at_once) : ""),
                   in.peak_bytes, limit, ErrorKind::InputFile);
    in.sigma_a_per_density = 1.0;
    if (o.sigma_a_per_density >= 0.0) {
        in.sigma_a_per_density = o.sigma_a_per_density;
    } else if (auto meta = in.file.metadata->getMetadata<openvdb::DoubleMetadata>(sigma_meta_key)) {
        in.sigma_a_per_density = meta->value();
    } else if (auto metaf = in.file.metadata->getMetadata<openvdb::FloatMetadata>(sigma_meta_key)) {
        in.sigma_a_per_density = double(metaf->value());
    }
    if (!(std::isfinite(in.sigma_a_per_density) && in.sigma_a_per_density >= 0.0))
        throw Error(ErrorKind::InputFile,
                    fmt::format("{}: metadata {} = {} is not a finite absorption >= 0 (1/m); "
                                "--sigma-a-per-density overrides it",
                                path, sigma_meta_key, in.sigma_a_per_density));
    return in;
}

bool same_file(const std::string& a, const std::string& b) {
    if (a == procedural_fire_input) return false;
    std::error_code ec;
    if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
    return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}

// Grids a previous bake added: replaced, not duplicated.
bool is_baked_grid(const std::string& name) {
    return name == "emission" || name == "emission_core" ||
           (name.rfind("emission_", 0) == 0 && name.size() > 11 && name.compare(name.size() - 2, 2, "nm") == 0);
}

// Runs `body(i)` for every frame: frames in parallel when there are at least as many
// as threads (each frame then single-threaded inside), else one after another with
// voxel parallelism inside. The first error is rethrown after all workers stop.
// How many frames for_each_frame bakes side by side.
int frames_at_once(size_t count) {
    const int threads = omp_get_max_threads();
    return count >= static_cast<size_t>(threads) && threads > 1 ? threads : 1;
}

template <typename Body>
void for_each_frame(size_t count, Body body) {
    const int threads = omp_get_max_threads();
    std::exception_ptr error;
    std::mutex error_mutex;
    const auto run = [&](size_t i) {
        try {
            body(i);
        } catch (...) {
            std::lock_guard<std::mutex> lock(error_mutex);
            if (!error) error = std::current_exception();
        }
    };
    if (count >= static_cast<size_t>(threads) && threads > 1) {
        // One level of parallelism: the per-frame loops inside run on their own thread.
        const int levels = omp_get_max_active_levels();
        omp_set_max_active_levels(1);
#pragma omp parallel for schedule(dynamic, 1)
        for (long i = 0; i < static_cast<long>(count); ++i) {
            bool failed;
            {
                std::lock_guard<std::mutex> lock(error_mutex);
                failed = static_cast<bool>(error);
            }
            if (!failed) run(static_cast<size_t>(i));
        }
        omp_set_max_active_levels(levels);
    } else {
        for (size_t i = 0; i < count && !error; ++i) run(i);
    }
    if (error) std::rethrow_exception(error);
}

// The baker's settings from the command line (everything but the adapting white).
BakeSettings bake_settings(const BakeOptions& o, const ColourPipeline& pipeline) {
    BakeSettings settings;
    settings.temperature_grid = o.temperature_grid;
    settings.density_grid = o.density_grid.empty() ? "density" : o.density_grid;
    settings.density_required = !o.density_grid.empty();
    settings.temperature_scale = o.temperature_scale;
    settings.sigma_a_per_density_per_m = o.sigma_a_per_density >= 0.0 ? o.sigma_a_per_density : 1.0;
    settings.colour_space = o.colour_space.empty()
                                ? pipeline.scene_linear_space()
                                : pipeline.require_emission_space(o.colour_space, "--colorspace");
    settings.adaptation = Adaptation::parse(o.adapt);
    settings.exposure_EV = o.exposure_EV;
    if (o.normalise_K && !(*o.normalise_K > 0.0))
        throw Error(ErrorKind::InvalidArgument,
                    fmt::format("--normalise {}: expected a temperature in kelvin (omit the option for physical units)",
                                *o.normalise_K));
    settings.normalise_temperature_K = o.normalise_K.value_or(0.0);
    settings.bands = o.bands;
    settings.invalid_temperatures =
        o.invalid == "zero" ? InvalidTemperaturePolicy::Zero : InvalidTemperaturePolicy::Error;
    settings.core_radiance_W_per_m2_sr = o.core_radiance;
    settings.fuel_grid = o.fuel_grid.empty() ? "fuel" : o.fuel_grid;
    return settings;
}

// Every frame's output can be written and its input exists, before any work.
void require_writable_plan(const std::vector<FramePaths>& plan, const BakeOptions& o) {
    if (!o.preview_strip.empty()) require_output_directory(o.preview_strip);
    for (const auto& f : plan) {
        std::string ext = fs::path(f.output).extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
        if (ext != ".vdb")
            throw Error(ErrorKind::InvalidArgument,
                        fmt::format("-o {}: pyre bake writes OpenVDB files, so the output must end in .vdb "
                                    "(pyre render makes EXR and PNG images of it)",
                                    f.output));
        if (same_file(f.input, f.output))
            throw Error(ErrorKind::OutputFile,
                        fmt::format("{}: output equals the input; pyre bake never overwrites its input",
                                    f.output));
        require_output_directory(f.output);
        std::error_code ec;
        if (f.input != procedural_fire_input && !fs::exists(f.input, ec))
            throw Error(ErrorKind::InputFile, fmt::format("{}: no such file", f.input));
    }
}

// The adapting white: fixed, none, or one emission-weighted temperature for the whole
// sequence (a survey pass over every frame first, so colours do not flicker).
std::optional<double> bake_adapting_white_K(const std::vector<FramePaths>& plan, const BakeOptions& o,
                                            const BakeSettings& settings, const MemoryLimit& limit,
                                            const GlobalOptions& global) {
    if (settings.adaptation.mode == Adaptation::Mode::Blackbody) return settings.adaptation.temperature_K;
    if (settings.adaptation.mode != Adaptation::Mode::Auto) return std::nullopt;
    // Summed in frame order once all are surveyed: the same white whichever frames
    // finish first, and on a farm, in every task.
    std::vector<TemperatureSurvey> surveys(plan.size());
    std::mutex progress_mutex;
    Progress progress("survey", static_cast<long>(plan.size()), global.quiet || plan.size() < 2);
    for_each_frame(plan.size(), [&](size_t i) {
        const FrameInput in = read_frame(plan[i].input, o, limit, frames_at_once(plan.size()));
        const TemperatureSurvey s = survey_temperature(*in.temperature, in.density.get(),
                                                       o.temperature_scale, in.sigma_a_per_density);
        // As the bake would: a bad density is named, not the sums it spoils.
        if (s.invalid_density_count > 0) {
            const auto& v = *s.first_invalid_density;
            throw Error(ErrorKind::Numerical,
                        fmt::format("{}: grid '{}' holds {} non-finite or negative densities of {} active voxels "
                                    "(first at voxel ({}, {}, {}))",
                                    plan[i].input, o.density_grid.empty() ? "density" : o.density_grid,
                                    s.invalid_density_count, s.active_voxels, v[0],
                                    v[1], v[2]));
        }
        if (s.invalid_count() > 0 && settings.invalid_temperatures == InvalidTemperaturePolicy::Error)
            throw Error(ErrorKind::Numerical,
                        fmt::format("{}: grid '{}' has invalid temperatures ({}, {}); use "
                                    "--invalid-temperatures zero to bake them as no emission",
                                    plan[i].input, o.temperature_grid, s.describe_invalid(),
                                    s.describe_first_invalid()));
        surveys[i] = s;
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress.advance();
    });
    progress.finish();
    TemperatureSurvey total;
    for (const TemperatureSurvey& s : surveys) total += s;
    const std::optional<double> adapting_K = auto_adapting_temperature_K(total);
    if (adapting_K && !std::isfinite(*adapting_K))
        throw Error(ErrorKind::Numerical,
                    fmt::format("auto adaptation: the emission-weighted temperature of {} frame(s) is not a "
                                "finite number (its weights, density x sigma_a per density x Y, overflow); "
                                "give --adapt a temperature, or a smaller --sigma-a-per-density",
                                plan.size()));
    if (!global.quiet) {
        if (adapting_K)
            std::fprintf(stderr, "pyre bake: auto adaptation: emission-weighted temperature %.1f K\n", *adapting_K);
        else
            std::fprintf(stderr, "pyre bake: auto adaptation: nothing emits (all below %.0f K); "
                                 "no adaptation\n", TemperatureTable::cutoff_K);
    }
    return adapting_K;
}

// bake_adapting_white_K through --survey FILE: read when it records this range's inputs
// and options, else surveyed and written (the white to 17 digits, or "none").
std::optional<double> surveyed_adapting_white_K(const FarmPlan& farm, const BakeOptions& o,
                                                const BakeSettings& settings, const ColourPipeline& pipeline,
                                                const std::string& options, const MemoryLimit& limit,
                                                const GlobalOptions& global) {
    if (o.farm.survey.empty() || settings.adaptation.mode != Adaptation::Mode::Auto) {
        if (o.farm.survey_only && !global.quiet)
            std::fprintf(stderr, "pyre bake: --survey-only: nothing to survey (--adapt is not auto)\n");
        return bake_adapting_white_K(farm.sequence, o, settings, limit, global);
    }
    InputHashes inputs;
    OutputKey key;
    key.add("command", "bake survey").add("version", version_string()).add("ocio", pipeline.description());
    key.add("options", options);
    for (const FramePaths& f : farm.sequence) key.add("surveyed", inputs.of(f.input));
    if (const std::optional<SurveyValues> kept = read_survey(o.farm.survey, key.hex())) {
        // "none", or a temperature the table covers; anything else is damage, surveyed again.
        const std::optional<double> white = survey_number(*kept, "adapting_white_K");
        const bool none = std::any_of(kept->begin(), kept->end(), [](const auto& v) {
            return v.first == "adapting_white_K" && v.second == "none";
        });
        if (none || (white && *white >= TemperatureTable::cutoff_K && *white <= TemperatureTable::max_K)) {
            if (!global.quiet)
                std::fprintf(stderr, "pyre bake: auto adaptation from %s: %s\n", o.farm.survey.c_str(),
                             white ? fmt::format("emission-weighted temperature {:.1f} K", *white).c_str()
                                   : "nothing emits; no adaptation");
            return none ? std::nullopt : white;
        }
        std::fprintf(stderr, "pyre bake: warning: %s records no valid adapting white: surveyed again\n",
                     o.farm.survey.c_str());
    }
    const std::optional<double> white = bake_adapting_white_K(farm.sequence, o, settings, limit, global);
    write_survey(o.farm.survey, key.hex(), {{"adapting_white_K", white ? exact_number(*white) : "none"}});
    return white;
}

// One frame baked: its input's grids but the baked ones, then emission, emission_core
// and the bands, with the baker's metadata.
BakedEmission bake_frame(const EmissionBaker& baker, FrameInput& in, const FramePaths& frame,
                         const std::string& key) {
    BakedEmission baked;
    try {
        baked = baker.bake(*in.temperature, in.density.get(), in.sigma_a_per_density, frame.input);
    } catch (const InvalidTemperatures& e) {
        throw Error(e.kind(), std::string(e.what()) + "; --invalid-temperatures zero bakes them as no emission");
    }
    if (in.fuel) baker.add_core(*in.fuel, baked, frame.input);
    openvdb::GridCPtrVec grids;
    for (const auto& g : in.file.grids)
        if (!is_baked_grid(g->getName())) grids.push_back(g);
    grids.push_back(baked.emission);
    if (baked.emission_core) grids.push_back(baked.emission_core);
    for (const auto& g : baked.bands) grids.push_back(g);
    openvdb::MetaMap meta = *in.file.metadata;
    baker.annotate(meta);
    meta.removeMeta(sigma_meta_key);
    meta.insertMeta(sigma_meta_key, openvdb::DoubleMetadata(in.sigma_a_per_density));
    // Blender draws voxel i of its caches over [i, i + 1): the baked frame says so, and
    // pyre render and the Blender importer place it as Blender does.
    if (is_mantaflow_cache(in.file) && !meta[voxel_convention_key])
        meta.insertMeta(voxel_convention_key, openvdb::StringMetadata("corner"));
    meta.removeMeta(kOutputKeyName);
    if (!key.empty()) meta.insertMeta(kOutputKeyName, openvdb::StringMetadata(key));
    write_vdb_atomic(frame.output, grids, meta);
    return baked;
}

void write_preview_strip(const std::string& path, const ColourPipeline& pipeline,
                         const std::optional<double>& adapting_K) {
    write_display_png(path, blackbody_strip(pipeline, adapting_K), pipeline, "", "", 0.0,
                      {{"pyre:content", "black bodies 800-3000 K, 2 K per column; top: no "
                                        "adaptation, bottom: adapted " +
                                            (adapting_K ? fmt::format("from {:.1f} K to D65", *adapting_K)
                                                        : std::string("(none)"))},
                       {"pyre:ocio_config", pipeline.description()}});
}

// The key of each frame of a task: the options and its input, and with --adapt auto
// every input of the range (they choose its white).
std::vector<std::string> frame_keys(const FarmPlan& plan, const BakeSettings& settings, const ColourPipeline& pipeline,
                                    const std::string& options) {
    if (!plan.pattern) return std::vector<std::string>(plan.task.size());  // one file: never skipped
    InputHashes inputs;
    const auto input_hash = [&](const std::string& path) {
        return path == procedural_fire_input ? std::string(path) : inputs.of(path);
    };
    std::vector<std::string> keys;
    for (const FramePaths& f : plan.task) {
        OutputKey key;
        key.add("command", "bake").add("version", version_string()).add("ocio", pipeline.description());
        key.add("options", options).add("input", input_hash(f.input));
        if (settings.adaptation.mode == Adaptation::Mode::Auto)
            for (const FramePaths& g : plan.sequence) key.add("surveyed", input_hash(g.input));
        keys.push_back(key.hex());
    }
    return keys;
}

// The key a VDB file records (its file metadata only is read).
std::optional<std::string> recorded_vdb_key(const std::string& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return std::nullopt;
    VdbReadOptions options;
    options.select = [](const std::vector<std::string>&) { return std::vector<std::string>(); };
    const VdbFile file = read_vdb(path, options);
    if (auto meta = file.metadata->getMetadata<openvdb::StringMetadata>(kOutputKeyName)) return meta->value();
    return std::nullopt;
}

int run_bake(const BakeOptions& o, const GlobalOptions& global, const CLI::App& cmd) {
    const MemoryLimit limit = memory_limit(global);
    const bool verbose = !global.quiet;
    const ColourPipeline pipeline = ColourPipeline::load(global.ocio_config);
    if (verbose && !pipeline.fallback_notice().empty())
        std::fprintf(stderr, "pyre bake: note: %s\n", pipeline.fallback_notice().c_str());
    const BakeSettings settings = bake_settings(o, pipeline);
    const FarmPlan farm = plan_farm_frames(o.input, o.output, o.frames, o.farm);
    require_writable_plan(farm.task, o);
    const std::string options = options_fingerprint(cmd, {"input", "--output", "--preview-strip"});
    if (o.farm.survey_only) {
        (void)surveyed_adapting_white_K(farm, o, settings, pipeline, options, limit, global);
        return 0;
    }
    const FramesToMake make =
        frames_to_make(farm, frame_keys(farm, settings, pipeline, options), o.farm, recorded_vdb_key, "bake", global.quiet);
    if (o.farm.pending) return print_pending(farm, make);
    const std::vector<FramePaths>& plan = make.frames;  // the task's frames still to bake
    const std::vector<std::string>& keys = make.keys;
    if (plan.empty() && o.preview_strip.empty()) return 0;
    // Over the whole range, also on a farm task: one white for the sequence.
    const std::optional<double> adapting_K = surveyed_adapting_white_K(farm, o, settings, pipeline, options, limit, global);

    const EmissionBaker baker(pipeline, settings, adapting_K);
    Progress progress("bake", static_cast<long>(plan.size()), global.quiet);
    std::mutex report_mutex;
    std::uint64_t voxels = 0, invalid = 0;
    bool warned_density = false;
    FrameFailures failures("bake", farm);
    const auto bake_one = [&](size_t i) {
        FrameInput in = read_frame(plan[i].input, o, limit, frames_at_once(plan.size()));
        if (verbose && i == 0) {
            std::lock_guard<std::mutex> lock(report_mutex);
            std::fprintf(stderr, "pyre bake: about %s of memory at peak (estimated)\n",
                         format_bytes(in.peak_bytes).c_str());
        }
        if (!in.density && verbose) {
            std::lock_guard<std::mutex> lock(report_mutex);
            if (!warned_density)
                std::fprintf(stderr, "pyre bake: note: %s has no 'density' grid: sigma_a = %g 1/m "
                                     "wherever temperature is active\n",
                             plan[i].input.c_str(), in.sigma_a_per_density);
            warned_density = true;
        }
        const BakedEmission baked = bake_frame(baker, in, plan[i], keys[i]);
        std::lock_guard<std::mutex> lock(report_mutex);
        voxels += baked.survey.active_voxels;
        invalid += baked.survey.invalid_count();
        if (baked.survey.invalid_count() > 0 && verbose)
            std::fprintf(stderr, "pyre bake: %s: %s baked as no emission\n", plan[i].input.c_str(),
                         baked.survey.describe_invalid().c_str());
        progress.advance();
    };
    // A frame that fails is reported and the others go on.
    for_each_frame(plan.size(), [&](size_t i) { failures.attempt(plan[i].frame, [&] { bake_one(i); }); });
    progress.finish();
    if (!o.preview_strip.empty()) write_preview_strip(o.preview_strip, pipeline, adapting_K);
    if (verbose)
        std::fprintf(stderr, "pyre bake: %zu frame(s), %llu active voxels, emission in '%s', "
                             "adaptation %s, scale %g\n",
                     plan.size(), static_cast<unsigned long long>(voxels), baker.colour_space().c_str(),
                     adapting_K ? fmt::format("{:.1f} K -> D65", *adapting_K).c_str() : "none",
                     baker.emission_scale());
    if (verbose)
        std::fprintf(stderr, "pyre bake: peak memory %s (measured: VmHWM)\n",
                     format_bytes(peak_resident_bytes_of_this_process()).c_str());
    return failures.exit_code(plan.size());
}

}  // namespace

CommandRun add_bake_command(CLI::App& app, const GlobalOptions& global) {
    auto o = std::make_shared<BakeOptions>();
    CLI::App* cmd = app.add_subcommand(
        "bake", "Bake black-body emission from temperature (K) and density into colour-managed "
                "`emission` (vec3s) and optional spectral band grids");
    cmd->add_option("input", o->input,
                    "Input .vdb, a frame pattern (fire.####.vdb, fire.%04d.vdb), or builtin:fire "
                    "(a procedural fire volume)")
        ->required();
    cmd->add_option("-o,--output", o->output, "Output .vdb or frame pattern (never the input)")->required();
    cmd->add_option("--frames", o->frames, "Frame range A-B for frame patterns");
    cmd->add_option("--temperature-grid", o->temperature_grid, "Temperature grid (float)")
        ->capture_default_str();
    cmd->add_option("--temperature-scale", o->temperature_scale,
                    "Kelvin per grid unit (1000 for Blender's 0-1 = 0-1000 K)")
        ->check(cli::number_in(0.0, 1e6, /*open=*/true))
        ->capture_default_str();
    cmd->add_option("--density-grid", o->density_grid,
                    "Density grid (float); default 'density' when present, else sigma_a is uniform");
    cmd->add_option("--sigma-a-per-density", o->sigma_a_per_density,
                    "Absorption per unit density, 1/m (default: the file's pyre:sigma_a_per_density, else 1)")
        ->check(cli::NonNegativeNumber);
    cmd->add_option("--colorspace", o->colour_space,
                    "OCIO colour space of `emission` (default: the config's scene_linear)");
    cmd->add_option("--adapt", o->adapt,
                    "Chromatic adaptation: auto (one emission-weighted temperature per sequence), "
                    "none, or a black-body temperature in K adapted to D65")
        ->capture_default_str();
    cmd->add_option("--exposure", o->exposure_EV, "Brightness scale in EV (x 2^EV)")->capture_default_str();
    cmd->add_option("--normalise,--normalize", o->normalise_K,
                    "Scale so that sigma_a = 1/m at this temperature (K) has Y = 1 (default: physical "
                    "units, W m^-3 sr^-1)");
    cmd->add_option("--bands", o->bands, "Also write N spectral band grids over 380-780 nm (0-400)")
        ->capture_default_str();
    cmd->add_option("--invalid-temperatures", o->invalid,
                    "NaN/Inf/negative temperatures: error (fail, with counts) or zero (no emission, reported)")
        ->check(CLI::IsMember({"error", "zero"}))
        ->capture_default_str();
    cmd->add_option("--preview-strip", o->preview_strip,
                    "Also write a PNG of black-body colours 800-3000 K through the config's default "
                    "display/view: top row unadapted, bottom row with this bake's adaptation");
    cmd->add_option("--core-radiance", o->core_radiance,
                    "Chemiluminescence of the reaction sheet {fuel = 0} into `emission_core` and the band "
                    "grids: total sheet radiance along its normal, W m^-2 sr^-1 (0: none; default: the "
                    "methane-air value of docs/blue_core.md)")
        ->check(cli::NonNegativeNumber)
        ->capture_default_str();
    cmd->add_option("--fuel-grid", o->fuel_grid,
                    "Fuel level set (float, m, zero on the reaction sheet); default 'fuel' when present");
    add_farm_options(cmd, o->farm);
    add_survey_options(cmd, o->farm, "--adapt auto's adapting white");
    return [o, cmd, &global]() { return run_bake(*o, global, *cmd); };
}

}  // namespace pyre::cli
