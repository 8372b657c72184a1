// GridMedium's grids read by pyre's own VDB decoder: no OpenVDB, no trees; every
// grid's values go straight from its bytes in the file into the dense lattice.
#include "pyre/medium/grid_medium.hpp"
#include "medium/medium_source.hpp"
#include "io/vdb_decoder.hpp"
#include "io/vdb_probe.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <memory>
#include <vector>

namespace pyre {

namespace {

bool same_lattice(const detail::VdbGridInfo& a, const detail::VdbGridInfo& b) {
    return a.voxel_size_m == b.voxel_size_m && a.world_origin_m == b.world_origin_m;
}

// Grid g's active index box `own` in the index space of `reference`'s lattice: the
// lattice voxels whose centres lie within g's active voxels (each widened by half a
// voxel), as the OpenVDB reader places them (Coord::round of the mapped corners).
detail::VdbIndexBox box_in_lattice_of(const detail::VdbGridInfo& reference, const detail::VdbGridInfo& g,
                                      const detail::VdbIndexBox& own) {
    if (own.empty() || same_lattice(g, reference)) return own;
    detail::VdbIndexBox box;
    for (int a = 0; a < 3; ++a) {
        const auto to_reference = [&](double index) {
            const double world = index * g.voxel_size_m[a] + g.world_origin_m[a];
            return (world - reference.world_origin_m[a]) * (1.0 / reference.voxel_size_m[a]);
        };
        box.min[a] = int(std::floor(to_reference(own.min[a] - 0.5) + 0.5 + 0.5));
        box.max[a] = int(std::floor(to_reference(own.max[a] + 0.5) - 0.5 + 0.5));
    }
    return box;
}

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
        }
        // Each grid's topology is a serial walk through its part of the file: the grids
        // are walked in parallel.
        const long count = static_cast<long>(grids.size());
        std::vector<detail::VdbIndexBox> boxes(grids.size());
        std::vector<std::exception_ptr> failures(grids.size());
#pragma omp parallel for schedule(dynamic, 1)
        for (long i = 0; i < count; ++i) {
            try {
                const detail::VdbGridInfo& g = info(grids[std::size_t(i)]);
                boxes[std::size_t(i)] = box_in_lattice_of(reference, g, decoder_.active_box(g));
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
        const std::array<int, 3> n{b.max[0] - b.min[0] + 1, b.max[1] - b.min[1] + 1, b.max[2] - b.min[2] + 1};
        const detail::VdbGridInfo& g = info(name);
        const detail::VdbGridInfo& reference = info(frame.reference_grid);
        if (same_lattice(g, reference))
            decoder_.fill(g, b.min, n, dst, stride, offset, scale);
        else
            resample_onto(reference, g, b.min, n, dst, stride, offset, scale);
    }

  private:
    const detail::VdbGridInfo& info(const std::string& name) const { return *decoder_.find(name); }

    // Grid `g`'s values trilinearly interpolated at the reference lattice's voxel
    // centres lo + (x, y, z): g decoded densely over the index box those centres touch,
    // then OpenVDB's BoxSampler at each centre (the same arithmetic, so both readers
    // give the same medium bit for bit).
    void resample_onto(const detail::VdbGridInfo& reference, const detail::VdbGridInfo& g,
                       std::array<int, 3> lo, std::array<int, 3> n, float* dst, std::size_t stride,
                       std::size_t offset, float scale) const {
        const int nc = g.value_type == "vec3s" ? 3 : 1;
        // The index of g's voxel at or below each lattice centre, per axis, and its weight.
        struct AxisSamples {
            std::vector<int> i0;
            std::vector<double> w;
        };
        std::array<AxisSamples, 3> axes;
        std::array<int, 3> src_lo{}, src_n{};
        for (int a = 0; a < 3; ++a) {
            const double inv_h = 1.0 / g.voxel_size_m[a];
            for (int x = 0; x < n[a]; ++x) {
                const double world = double(lo[a] + x) * reference.voxel_size_m[a] + reference.world_origin_m[a];
                const double q = (world - g.world_origin_m[a]) * inv_h;
                const double q0 = std::floor(q);
                axes[a].i0.push_back(int(q0));
                axes[a].w.push_back(q - q0);
            }
            src_lo[a] = axes[a].i0.front();
            src_n[a] = axes[a].i0.back() + 2 - src_lo[a];
        }
        const std::size_t src_floats =
            std::size_t(src_n[0]) * std::size_t(src_n[1]) * std::size_t(src_n[2]) * std::size_t(nc);
        std::vector<float> src(src_floats);
        decoder_.fill(g, src_lo, src_n, src.data(), std::size_t(nc), 0, 1.0f);
        const auto at = [&](int x, int y, int z, int c) {
            return src[((std::size_t(z) * std::size_t(src_n[1]) + std::size_t(y)) * std::size_t(src_n[0]) +
                        std::size_t(x)) * std::size_t(nc) + std::size_t(c)];
        };
        // BoxSampler::trilinearInterpolation's order and rounding: a + float((b − a)·w).
        const auto lerp = [](float a, float b, double w) { return a + float(double(b - a) * w); };
#pragma omp parallel for schedule(static)
        for (int z = 0; z < n[2]; ++z)
            for (int y = 0; y < n[1]; ++y)
                for (int x = 0; x < n[0]; ++x) {
                    const int i = axes[0].i0[std::size_t(x)] - src_lo[0];
                    const int j = axes[1].i0[std::size_t(y)] - src_lo[1];
                    const int k = axes[2].i0[std::size_t(z)] - src_lo[2];
                    const double u = axes[0].w[std::size_t(x)], v = axes[1].w[std::size_t(y)],
                                 w = axes[2].w[std::size_t(z)];
                    float* out = dst + ((std::size_t(z) * std::size_t(n[1]) + std::size_t(y)) * std::size_t(n[0]) +
                                        std::size_t(x)) * stride + offset;
                    for (int c = 0; c < nc; ++c) {
                        const float x0 = lerp(lerp(at(i, j, k, c), at(i, j, k + 1, c), w),
                                              lerp(at(i, j + 1, k, c), at(i, j + 1, k + 1, c), w), v);
                        const float x1 = lerp(lerp(at(i + 1, j, k, c), at(i + 1, j, k + 1, c), w),
                                              lerp(at(i + 1, j + 1, k, c), at(i + 1, j + 1, k + 1, c), w), v);
                        out[c] = lerp(x0, x1, u) * scale;
                    }
                }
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
            return fallback(path, options);
        }
        throw Error(ErrorKind::InputFile, path + ": " + e.what() + ", which pyre's own VDB reader does not read");
    } catch (const std::exception& e) {
        throw corrupt(e);
    }
    try {
        return from_source(NativeMediumSource(path, *decoder), options);
    } catch (const detail::VdbUnsupported& e) {
        throw Error(ErrorKind::InputFile, path + ": " + e.what() + ", which pyre's own VDB reader does not read");
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw corrupt(e);
    }
}

}  // namespace pyre
