// GridMedium's grids read by pyre's own VDB decoder: no OpenVDB, no trees; every
// grid's values go straight from its bytes in the file into the dense lattice.
#include "pyre/medium/grid_medium.hpp"
#include "medium/medium_source.hpp"
#include "io/vdb_decoder.hpp"
#include "io/vdb_probe.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <vector>

namespace pyre {

namespace {

class NativeMediumSource final : public detail::MediumSource {
  public:
    NativeMediumSource(const std::string& path, const detail::VdbDecoder& decoder)
        : path_(path), decoder_(decoder) {}

    const std::string& path() const override { return path_; }
    std::string value_type(const std::string& name) const override {
        const auto* grid = decoder_.find(name);
        return grid ? grid->value_type : std::string();
    }
    std::string describe_grids() const override {
        std::vector<std::pair<std::string, std::string>> listing;
        for (const auto& grid : decoder_.grids()) listing.emplace_back(grid.name, grid.value_type);
        return detail::describe_grid_list(listing);
    }
    detail::VdbMetaValue metadata(const std::string& grid, const std::string& key) const override {
        const detail::VdbMetaValue* v = nullptr;
        if (grid.empty()) {
            v = detail::find_meta(decoder_.file_metadata(), key);
        } else if (const auto* g = decoder_.find(grid)) {
            v = detail::find_meta(g->metadata, key);
        }
        return v ? *v : detail::VdbMetaValue{};
    }
    detail::LatticePlacement placement(const std::vector<std::string>& grids) const override {
        const detail::VdbGridInfo& reference = info(grids.front());
        for (const auto& name : grids) {
            const detail::VdbGridInfo& g = info(name);
            const auto& vs = g.voxel_size_m;
            detail::require_voxel_size(path_, name, {vs[0], vs[1], vs[2]});
            if (!(vs[0] > 0.0) || std::abs(vs[0] - vs[1]) > 1e-6 * vs[0] ||
                std::abs(vs[0] - vs[2]) > 1e-6 * vs[0])
                throw detail::not_axis_aligned(path_, name);
            if (g.voxel_size_m != reference.voxel_size_m || g.world_origin_m != reference.world_origin_m)
                throw detail::VdbUnsupported("grids '" + name + "' and '" + reference.name +
                                             "' lie on different lattices");
        }
        // Each grid's topology is a serial walk through its part of the file: the grids
        // are walked in parallel.
        const long count = static_cast<long>(grids.size());
        std::vector<detail::VdbIndexBox> boxes(grids.size());
        std::vector<std::exception_ptr> failures(grids.size());
#pragma omp parallel for schedule(dynamic, 1)
        for (long i = 0; i < count; ++i) {
            try {
                boxes[std::size_t(i)] = decoder_.active_box(info(grids[std::size_t(i)]));
            } catch (...) {
                failures[std::size_t(i)] = std::current_exception();
            }
        }
        for (const auto& failure : failures)
            if (failure) std::rethrow_exception(failure);
        detail::LatticePlacement f;
        f.reference_grid = grids.front();
        for (const detail::VdbIndexBox& b : boxes) {
            if (b.empty()) continue;
            if (f.box.empty()) {
                f.box = b;
                continue;
            }
            for (int a = 0; a < 3; ++a) {
                f.box.min[a] = std::min(f.box.min[a], b.min[a]);
                f.box.max[a] = std::max(f.box.max[a], b.max[a]);
            }
        }
        f.voxel_size_m = reference.voxel_size_m[0];
        const auto& o = reference.world_origin_m;
        const auto& vs = reference.voxel_size_m;
        const auto& lo = f.box.min;
        f.world_origin = Vec3(o[0] + lo[0] * vs[0], o[1] + lo[1] * vs[1], o[2] + lo[2] * vs[2]);
        return f;
    }
    void fill(const std::string& name, const detail::LatticePlacement& frame, float* dst,
              std::size_t stride, std::size_t offset, float scale) const override {
        const auto& b = frame.box;
        decoder_.fill(info(name), b.min,
                      {b.max[0] - b.min[0] + 1, b.max[1] - b.min[1] + 1, b.max[2] - b.min[2] + 1},
                      dst, stride, offset, scale);
    }

  private:
    const detail::VdbGridInfo& info(const std::string& name) const { return *decoder_.find(name); }
    const std::string& path_;
    const detail::VdbDecoder& decoder_;
};

}  // namespace

GridMedium GridMedium::load(const std::string& path, const MediumOptions& options, Loader fallback) {
    detail::require_vdb_file(path);
    try {
        const detail::VdbDecoder decoder(path);
        return from_source(NativeMediumSource(path, decoder), options);
    } catch (const detail::VdbUnsupported& e) {
        if (fallback) return fallback(path, options);
        throw Error(ErrorKind::InputFile, path + ": " + e.what() +
                                              ", which pyre's own VDB reader does not read");
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(ErrorKind::InputFile,
                    path + ": truncated or corrupt VDB file (" + std::string(e.what()) + ")");
    }
}

}  // namespace pyre
