#include "simulate_io/simulate_output.hpp"

#include "pyre/core/error.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/medium/grid_medium.hpp"
#include "pyre/core/version.hpp"
#include "sim/fire_solver.hpp"
#include "scene/scene_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace pyre::cli {
namespace {

// The default adapting white is a black body this many times hotter than T_max: the
// hottest gas then renders yellow-white and cooler gas orange to red, as fire looks
// to an observer adapted to its surroundings (adapting to T_max itself renders the
// whole flame near white). A scene's output.adapt_white_K overrides it.
constexpr double kAdaptingWhitePerTmax = 1.5;

openvdb::GridBase::Ptr find_grid(const openvdb::GridPtrVec& grids, const std::string& name) {
    for (const auto& g : grids)
        if (g && g->getName() == name) return g;
    return nullptr;
}

template <typename GridT>
void require_finite_grid(const GridT& grid, int frame) {
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        bool finite = true;
        if constexpr (std::is_same_v<typename GridT::ValueType, float>) finite = std::isfinite(*it);
        else finite = std::isfinite((*it)[0]) && std::isfinite((*it)[1]) && std::isfinite((*it)[2]);
        if (finite) continue;
        const openvdb::CoordBBox box = it.getBoundingBox();
        const openvdb::Coord ijk = box.min();
        const openvdb::Vec3d xyz = grid.transform().indexToWorld(ijk);
        throw Error(ErrorKind::Numerical,
                    fmt::format("frame {}: grid '{}' holds a non-finite value (NaN or Inf) at voxel ({}, {}, {}), "
                                "position ({:.4g}, {:.4g}, {:.4g}) m",
                                frame, grid.getName(), ijk.x(), ijk.y(), ijk.z(), xyz.x(), xyz.y(), xyz.z()));
    }
}

// Inserts or replaces `key` (whatever type an earlier value had).
template <typename MetaT, typename T>
void set_meta(openvdb::MetaMap& meta, const std::string& key, const T& value) {
    meta.removeMeta(key);
    meta.insertMeta(key, MetaT(value));
}

BakeSettings bake_settings(const sim::Scene& scene) {
    BakeSettings s;
    s.bands = scene.emission_bands;
    s.adaptation.mode = Adaptation::Mode::Blackbody;
    s.adaptation.temperature_K = sequence_adapting_white_K(scene);
    s.invalid_temperatures = InvalidTemperaturePolicy::Error;
    return s;
}

}  // namespace

double sequence_adapting_white_K(const sim::Scene& scene) {
    if (scene.adapt_white_K > 0.0) return scene.adapt_white_K;
    return std::clamp(kAdaptingWhitePerTmax * scene.T_max_K, 1000.0, 25000.0);
}

std::string frame_path(const std::string& dir, int frame) { return fmt::format("{}/fire.{:04d}.vdb", dir, frame); }

void require_finite(const openvdb::GridPtrVec& grids, int frame) {
    for (const auto& g : grids) {
        if (!g) continue;
        if (auto f = openvdb::GridBase::grid<openvdb::FloatGrid>(g)) require_finite_grid(*f, frame);
        else if (auto v = openvdb::GridBase::grid<openvdb::Vec3SGrid>(g)) require_finite_grid(*v, frame);
    }
}

std::uint64_t simulate_memory_bytes(const sim::Scene& scene) {
    constexpr std::uint64_t kProcessBytes = std::uint64_t(56) << 20;
    const std::uint64_t velocity_cells =
        std::uint64_t(scene.cells[0]) * std::uint64_t(scene.cells[1]) * std::uint64_t(scene.cells[2]);
    const std::uint64_t r = std::uint64_t(std::max(1, scene.scalar_upres));
    return kProcessBytes + sim::FireSolver::state_bytes(scene) + velocity_cells * 94 + velocity_cells * r * r * r * 24;
}

FrameWriter::FrameWriter(const sim::Scene& scene, const ColourPipeline& pipeline, double adapting_white_K)
    : scene_(scene), adapting_white_K_(adapting_white_K), scene_toml_(sim::scene_to_toml(scene)) {
    BakeSettings settings = bake_settings(scene);
    settings.adaptation.temperature_K = adapting_white_K;
    baker_ = std::make_unique<EmissionBaker>(pipeline, settings, adapting_white_K);
}

openvdb::GridPtrVec FrameWriter::frame_grids(int frame, const openvdb::GridPtrVec& solver_grids) const {
    require_finite(solver_grids, frame);
    auto temperature = openvdb::GridBase::grid<openvdb::FloatGrid>(find_grid(solver_grids, "temperature"));
    if (!temperature)
        throw Error(ErrorKind::Numerical, fmt::format("frame {}: the solver produced no float 'temperature' grid", frame));
    auto density = openvdb::GridBase::grid<openvdb::FloatGrid>(find_grid(solver_grids, "density"));
    if (!density)
        throw Error(ErrorKind::Numerical, fmt::format("frame {}: the solver produced no float 'density' grid", frame));

    openvdb::GridPtrVec out;
    for (const auto& g : solver_grids) {
        if (!g) continue;
        out.push_back(g);
        if (g->getName() == "vel") {
            // The common alias, instanced: it shares vel's tree, stored once in the file.
            auto alias = g->copyGrid();
            alias->setName("velocity");
            out.push_back(alias);
        }
    }
    const std::string where = fmt::format("frame {}", frame);
    BakedEmission baked = baker_->bake(*temperature, density.get(), sim::kSigmaAPerDensityPerM, where);
    // The blue core's chemiluminescence from the front (docs/blue_core.md): its own
    // grid, added to the band grids, never to `emission`.
    if (auto fuel = openvdb::GridBase::grid<openvdb::FloatGrid>(find_grid(solver_grids, "fuel")))
        baker_->add_core(*fuel, baked, where);
    out.push_back(baked.emission);
    if (baked.emission_core) out.push_back(baked.emission_core);
    for (auto& band : baked.bands) out.push_back(band);
    return out;
}

openvdb::MetaMap FrameWriter::frame_metadata(int frame, double time_s) const {
    openvdb::MetaMap meta;
    baker_->annotate(meta);
    set_meta<openvdb::StringMetadata>(meta, "pyre:version", version_string());
    set_meta<openvdb::Int32Metadata>(meta, "pyre:frame", frame);
    set_meta<openvdb::DoubleMetadata>(meta, "pyre:time_s", time_s);
    set_meta<openvdb::DoubleMetadata>(meta, "pyre:fps", scene_.fps);
    set_meta<openvdb::StringMetadata>(meta, "pyre:units", "lengths in metres, y up; temperature in kelvin; vel in m/s; "
                                            "fuel: signed distance in metres, negative inside the blue core "
                                            "(-phi of Nguyen02); sigma_a = density * pyre:sigma_a_per_density (1/m)");
    set_meta<openvdb::DoubleMetadata>(meta, "pyre:adapting_white_K", adapting_white_K_);
    // The simulation domain, [origin, origin + cells x cell size]: the room a renderer
    // puts around the fire, the same in every frame (the active voxels are not).
    openvdb::Vec3d domain_min_m, domain_max_m;
    for (int a = 0; a < 3; ++a) {
        domain_min_m[a] = scene_.origin_m[a];
        domain_max_m[a] = scene_.origin_m[a] + scene_.cells[a] * scene_.cell_size_m;
    }
    set_meta<openvdb::Vec3DMetadata>(meta, domain_min_key, domain_min_m);
    set_meta<openvdb::Vec3DMetadata>(meta, domain_max_key, domain_max_m);
    set_meta<openvdb::StringMetadata>(meta, "pyre:scene_name", scene_.name);
    set_meta<openvdb::StringMetadata>(meta, "pyre:scene", scene_toml_);
    return meta;
}

void FrameWriter::write(const std::string& path, int frame, double time_s,
                        const openvdb::GridPtrVec& solver_grids) const {
    const openvdb::GridPtrVec grids = frame_grids(frame, solver_grids);
    openvdb::GridCPtrVec cgrids(grids.begin(), grids.end());
    openvdb::MetaMap meta = frame_metadata(frame, time_s);
    set_meta<openvdb::DoubleMetadata>(meta, "pyre:sigma_a_per_density", sim::kSigmaAPerDensityPerM);
    write_vdb_atomic(path, cgrids, meta);
}

}  // namespace pyre::cli
