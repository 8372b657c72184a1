// GridMedium's grids read by pyre's own VDB decoder: no OpenVDB, no trees; every
// grid's values go straight from its bytes in the file into the dense lattice.
#include "pyre/medium/grid_medium.hpp"
#include "medium/medium_source.hpp"
#include "io/vdb_decoder.hpp"
#include "io/vdb_probe.hpp"
#include "medium/lattice_resample.hpp"

#include <new>
#include <algorithm>
#include <climits>
#include <cstdint>
#include <exception>
#include <memory>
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
        for (const auto& name : grids) {
            const auto e = detail::voxel_edges_m(info(name));
            detail::require_voxel_size(path_, name, {e[0], e[1], e[2]});
        }
        const detail::AxisLattice L = detail::lattice_for(info(grids.front()));
        // Each grid's topology is a serial walk through its part of the file: the grids
        // are walked in parallel.
        const long count = static_cast<long>(grids.size());
        std::vector<detail::VdbIndexBox> boxes(grids.size());
        std::vector<std::exception_ptr> failures(grids.size());
#pragma omp parallel for schedule(dynamic, 1)
        for (long i = 0; i < count; ++i) {
            try {
                const detail::VdbGridInfo& g = info(grids[std::size_t(i)]);
                boxes[std::size_t(i)] = detail::box_on_lattice(g, decoder_.active_box(g), L);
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
        f.voxel_size_m = L.h_m[0];
        const auto& lo = f.box.min;
        f.world_origin = Vec3(L.origin_m[0] + lo[0] * L.h_m[0], L.origin_m[1] + lo[1] * L.h_m[1],
                              L.origin_m[2] + lo[2] * L.h_m[2]);
        return f;
    }
    std::vector<detail::VdbIndexBox> node_boxes(const std::string& name,
                                                const detail::LatticePlacement& frame) const override {
        const detail::VdbGridInfo& g = info(name);
        const detail::AxisLattice L = detail::lattice_for(info(frame.reference_grid));
        const auto bg = decoder_.background(g);
        if (bg[0] != 0.0f || bg[1] != 0.0f || bg[2] != 0.0f) return {frame.box};
        std::vector<detail::VdbIndexBox> boxes = decoder_.node_boxes(g);
        if (detail::on_lattice(g, L)) return boxes;
        // Resampled: a lattice voxel's value is non-zero only within one of the grid's
        // voxels of a node, so each node box widened by one voxel, placed on the lattice
        // (box_on_lattice rounds half a voxel in), and widened by one lattice voxel.
        const auto widen = [](detail::VdbIndexBox b) {
            for (int a = 0; a < 3; ++a) {
                b.min[a] = b.min[a] > INT32_MIN ? b.min[a] - 1 : b.min[a];
                b.max[a] = b.max[a] < INT32_MAX ? b.max[a] + 1 : b.max[a];
            }
            return b;
        };
        for (detail::VdbIndexBox& b : boxes) b = widen(detail::box_on_lattice(g, widen(b), L));
        return boxes;
    }
    bool fills_windows(const std::string& name, const detail::LatticePlacement& frame) const override {
        return detail::on_lattice(info(name), detail::lattice_for(info(frame.reference_grid)));
    }
    void fill_windows(const std::string& name, const detail::LatticePlacement& frame,
                      const std::vector<std::array<int, 3>>& origins, float* dst, std::size_t stride,
                      std::size_t offset, float scale) const override {
        decoder_.fill_windows(info(name), origins, 9, frame.box, dst, stride, offset, scale);
    }
    std::uint64_t fill_scratch_bytes(const std::string& name, const detail::LatticePlacement& frame) const override {
        const detail::VdbGridInfo& g = info(name);
        const detail::AxisLattice L = detail::lattice_for(info(frame.reference_grid));
        if (detail::on_lattice(g, L)) return 0;
        const detail::VdbIndexBox box = detail::source_box(g, L, block_of(frame), decoder_.active_box(g));
        return box.empty() ? 0 : points(box) * components(g) * sizeof(float);
    }
    void fill(const std::string& name, const detail::LatticePlacement& frame, float* dst,
              std::size_t stride, std::size_t offset, float scale) const override {
        const detail::VdbGridInfo& g = info(name);
        const detail::AxisLattice L = detail::lattice_for(info(frame.reference_grid));
        const detail::LatticeBlock block = block_of(frame);
        if (detail::on_lattice(g, L)) {
            decoder_.fill(g, block.lo, block.n, dst, stride, offset, scale);
            return;
        }
        // Another lattice: the grid decoded over the box its samples read, then
        // interpolated at the lattice's voxel centres.
        detail::SourceValues source;
        source.components = int(components(g));
        source.outside = decoder_.background(g);
        source.box = detail::source_box(g, L, block, decoder_.active_box(g));
        if (!source.box.empty()) {
            source.values.assign(points(source.box) * components(g), 0.0f);
            const auto& b = source.box;
            decoder_.fill(g, b.min, {b.max[0] - b.min[0] + 1, b.max[1] - b.min[1] + 1, b.max[2] - b.min[2] + 1},
                          source.values.data(), components(g), 0, 1.0f);
        }
        detail::resample(g, source, L, block, dst, stride, offset, scale);
    }

  private:
    const detail::VdbGridInfo& info(const std::string& name) const { return *decoder_.find(name); }
    static std::size_t components(const detail::VdbGridInfo& g) { return g.value_type == "vec3s" ? 3 : 1; }
    static std::uint64_t points(const detail::VdbIndexBox& b) {
        return std::uint64_t(b.max[0] - b.min[0] + 1) * std::uint64_t(b.max[1] - b.min[1] + 1) *
               std::uint64_t(b.max[2] - b.min[2] + 1);
    }
    static detail::LatticeBlock block_of(const detail::LatticePlacement& frame) {
        const auto& b = frame.box;
        return {b.min, {b.max[0] - b.min[0] + 1, b.max[1] - b.min[1] + 1, b.max[2] - b.min[2] + 1}};
    }
    const std::string& path_;
    const detail::VdbDecoder& decoder_;
};

}  // namespace

GridMedium GridMedium::load(const std::string& path, const MediumOptions& options, Loader fallback,
                            std::string* fallback_reason) {
    detail::require_vdb_file(path);
    const auto corrupt = [&](const std::exception& e) {
        return Error(ErrorKind::InputFile, path + ": truncated or corrupt VDB file (" + std::string(e.what()) + ")");
    };
    std::unique_ptr<detail::VdbDecoder> decoder;
    try {
        decoder = std::make_unique<detail::VdbDecoder>(path);
    } catch (const detail::VdbUnsupported& e) {
        // The header parsed and names a layout the decoder does not read (a file written
        // to a stream, another format version): the one case for the fallback.
        if (fallback) {
            if (fallback_reason) *fallback_reason = e.what();
            try {
                return fallback(path, options);
            } catch (const Error& failed) {
                throw Error(failed.kind(), std::string(failed.what()) + " (read through OpenVDB: " + e.what() + ")");
            }
        }
        throw Error(ErrorKind::InputFile, path + ": " + e.what() + ", which pyre's own VDB reader does not read");
    } catch (const std::bad_alloc&) {
        throw;  // out of memory, not a bad file
    } catch (const std::exception& e) {
        throw corrupt(e);
    }
    try {
        return from_source(NativeMediumSource(path, *decoder), options);
    } catch (const detail::VdbUnsupported& e) {
        throw Error(ErrorKind::InputFile, path + ": " + e.what() + ", which pyre's own VDB reader does not read");
    } catch (const Error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw;  // out of memory, not a bad file
    } catch (const std::exception& e) {
        throw corrupt(e);
    }
}

}  // namespace pyre
