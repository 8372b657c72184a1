// GridMedium's grids read through OpenVDB: any linear axis-aligned transforms, each
// grid resampled onto the first one's lattice when they differ.
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/medium/grid_medium.hpp"
#include "medium/medium_source.hpp"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>

#include <cmath>
#include <cstring>

namespace pyre {

namespace {

using openvdb::Coord;
using openvdb::CoordBBox;

// The marcher's lattice needs uniform, axis-aligned voxels (what the dense cache assumes).
void require_axis_aligned(const std::string& path, const openvdb::GridBase& grid) {
    const auto& xform = grid.transform();
    const auto vs = xform.voxelSize();
    detail::require_voxel_size(path, grid.getName(), {vs[0], vs[1], vs[2]});
    bool ok = xform.isLinear() && std::abs(vs[0] - vs[1]) <= 1e-6 * vs[0] &&
              std::abs(vs[0] - vs[2]) <= 1e-6 * vs[0] && vs[0] > 0.0;
    if (ok) {
        const openvdb::Mat4d m = xform.baseMap()->getAffineMap()->getMat4();
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                if (r != c && std::abs(m(r, c)) > 1e-9 * vs[0]) ok = false;
        for (int a = 0; a < 3; ++a)
            if (m(a, a) <= 0.0) ok = false;
    }
    if (!ok) throw detail::not_axis_aligned(path, grid.getName());
}

// Writes grid values at the lattice's voxels through put(v, value): background where
// the tree has nothing; all leaf values (active or not, as OpenVDB's samplers read
// them) and tile values; resampled trilinearly when the grid's transform differs from
// the lattice's. The destination starts zeroed and put(v, zero) must leave it so: a
// background of zero bits is then not written.
template <typename GridT, typename Put>
void fill_from_grid(const GridT& grid, const openvdb::math::Transform& reference,
                    const CoordBBox& box, Put put) {
    using TreeT = typename GridT::TreeType;
    using ValueT = typename GridT::ValueType;
    const Coord lo = box.min();
    const Coord n = box.dim();
    const auto voxel_index = [&](int x, int y, int z) {
        return (static_cast<std::size_t>(z) * n.y() + y) * n.x() + x;
    };
    const auto index = [&](const Coord& c) {
        return voxel_index(c.x() - lo.x(), c.y() - lo.y(), c.z() - lo.z());
    };
    const ValueT background = grid.background();
    const ValueT zero{};
    if (std::memcmp(&background, &zero, sizeof(ValueT)) != 0) {
        const long count = static_cast<long>(n.x()) * n.y() * n.z();
#pragma omp parallel for schedule(static)
        for (long v = 0; v < count; ++v) put(static_cast<std::size_t>(v), background);
    }

    if (grid.transform() != reference) {
        // Different resolution or offset: trilinear resampling at the lattice's centres.
#pragma omp parallel
        {
            openvdb::tools::GridSampler<typename GridT::ConstAccessor, openvdb::tools::BoxSampler>
                sampler(grid.getConstAccessor(), grid.transform());
#pragma omp for schedule(static)
            for (int z = 0; z < n.z(); ++z)
                for (int y = 0; y < n.y(); ++y)
                    for (int x = 0; x < n.x(); ++x) {
                        const openvdb::Vec3d w = reference.indexToWorld(
                            openvdb::Vec3d(lo.x() + x, lo.y() + y, lo.z() + z));
                        put(voxel_index(x, y, z), sampler.wsSample(w));
                    }
        }
        return;
    }
    // Tiles above the leaf level (active or inactive).
    {
        auto it = grid.tree().cbeginValueAll();
        it.setMaxDepth(it.getLeafDepth() - 1);
        for (; it; ++it) {
            CoordBBox tile;
            it.getBoundingBox(tile);
            tile.intersect(box);
            if (tile.empty()) continue;
            const auto value = *it;
            for (int z = tile.min().z(); z <= tile.max().z(); ++z)
                for (int y = tile.min().y(); y <= tile.max().y(); ++y)
                    for (int x = tile.min().x(); x <= tile.max().x(); ++x)
                        put(index(Coord(x, y, z)), value);
        }
    }
    // Leaves, in parallel: each leaf writes its own voxels.
    using LeafT = typename TreeT::LeafNodeType;
    constexpr int dim = static_cast<int>(LeafT::DIM);
    openvdb::tree::LeafManager<const TreeT> leaves(grid.tree());
    const long leaf_count = static_cast<long>(leaves.leafCount());
#pragma omp parallel for schedule(dynamic, 16)
    for (long l = 0; l < leaf_count; ++l) {
        const LeafT& leaf = leaves.leaf(static_cast<std::size_t>(l));
        const CoordBBox node = leaf.getNodeBoundingBox();
        if (!box.hasOverlap(node)) continue;
        if (box.isInside(node)) {
            // Whole leaf inside: straight from its buffer (offset = x·DIM² + y·DIM + z).
            const ValueT* values = leaf.buffer().data();
            const Coord o = node.min() - lo;
            for (int z = 0; z < dim; ++z)
                for (int y = 0; y < dim; ++y) {
                    const std::size_t row = voxel_index(o.x(), o.y() + y, o.z() + z);
                    for (int x = 0; x < dim; ++x)
                        put(row + static_cast<std::size_t>(x), values[(x * dim + y) * dim + z]);
                }
            continue;
        }
        for (auto v = leaf.cbeginValueAll(); v; ++v) {
            const Coord c = v.getCoord();
            if (box.isInside(c)) put(index(c), *v);
        }
    }
}

// `grid`'s active box in `reference`'s index space.
CoordBBox active_box(const openvdb::GridBase& grid, const openvdb::math::Transform& reference) {
    const CoordBBox own = grid.evalActiveVoxelBoundingBox();
    if (own.empty() || grid.transform() == reference) return own;
    // Map the other grid's widened box into the reference index space.
    const openvdb::Vec3d a = reference.worldToIndex(
        grid.transform().indexToWorld(own.min().asVec3d() - openvdb::Vec3d(0.5)));
    const openvdb::Vec3d b = reference.worldToIndex(
        grid.transform().indexToWorld(own.max().asVec3d() + openvdb::Vec3d(0.5)));
    return CoordBBox(Coord::round(a + openvdb::Vec3d(0.5)), Coord::round(b - openvdb::Vec3d(0.5)));
}

detail::VdbMetaValue meta_value(const openvdb::MetaMap& meta, const std::string& key) {
    if (auto v = meta.getMetadata<openvdb::BoolMetadata>(key)) return v->value();
    if (auto v = meta.getMetadata<openvdb::Int32Metadata>(key)) return v->value();
    if (auto v = meta.getMetadata<openvdb::Int64Metadata>(key)) return v->value();
    if (auto v = meta.getMetadata<openvdb::FloatMetadata>(key)) return v->value();
    if (auto v = meta.getMetadata<openvdb::DoubleMetadata>(key)) return v->value();
    if (auto v = meta.getMetadata<openvdb::StringMetadata>(key)) return v->value();
    if (auto v = meta.getMetadata<openvdb::Vec3DMetadata>(key))
        return std::array<double, 3>{v->value()[0], v->value()[1], v->value()[2]};
    return {};
}

class OpenVdbMediumSource final : public detail::MediumSource {
  public:
    explicit OpenVdbMediumSource(const VdbFile& file) : file_(file) {}

    const std::string& path() const override { return file_.path; }
    std::string value_type(const std::string& name) const override {
        const auto grid = file_.find(name);
        return grid ? grid->valueType() : std::string();
    }
    std::string describe_grids() const override { return file_.describe_grids(); }
    detail::VdbMetaValue metadata(const std::string& grid, const std::string& key) const override {
        if (grid.empty()) return meta_value(*file_.metadata, key);
        const auto g = file_.find(grid);
        return g ? meta_value(*g, key) : detail::VdbMetaValue{};
    }
    detail::LatticePlacement placement(const std::vector<std::string>& grids) const override {
        const auto& reference = grid(grids.front()).transform();
        CoordBBox box;
        for (const auto& name : grids) {
            require_axis_aligned(file_.path, grid(name));
            box.expand(active_box(grid(name), reference));
        }
        detail::LatticePlacement f;
        f.reference_grid = grids.front();
        if (!box.empty()) {
            f.box.min = {box.min().x(), box.min().y(), box.min().z()};
            f.box.max = {box.max().x(), box.max().y(), box.max().z()};
        }
        f.voxel_size_m = reference.voxelSize()[0];
        const openvdb::Vec3d o = reference.indexToWorld(box.min().asVec3d());
        f.world_origin = Vec3(o.x(), o.y(), o.z());
        return f;
    }
    void fill(const std::string& name, const detail::LatticePlacement& frame, float* dst,
              std::size_t stride, std::size_t offset, float scale) const override {
        const auto& reference = grid(frame.reference_grid).transform();
        const CoordBBox box(Coord(frame.box.min[0], frame.box.min[1], frame.box.min[2]),
                            Coord(frame.box.max[0], frame.box.max[1], frame.box.max[2]));
        const openvdb::GridBase& g = grid(name);
        if (const auto* f = dynamic_cast<const openvdb::FloatGrid*>(&g)) {
            fill_from_grid(*f, reference, box, [&](std::size_t v, float value) {
                dst[v * stride + offset] = value * scale;
            });
        } else if (const auto* e = dynamic_cast<const openvdb::Vec3SGrid*>(&g)) {
            fill_from_grid(*e, reference, box, [&](std::size_t v, const openvdb::Vec3s& value) {
                float* out = dst + v * stride + offset;
                for (int c = 0; c < 3; ++c) out[c] = value[c] * scale;
            });
        } else {
            throw Error(ErrorKind::InputFile, file_.path + ": grid '" + name + "' holds " +
                                                  g.valueType() + " values");
        }
    }

  private:
    const openvdb::GridBase& grid(const std::string& name) const { return *file_.find(name); }
    const VdbFile& file_;
};

}  // namespace

GridMedium medium_from_openvdb(const VdbFile& file, const MediumOptions& options) {
    initialize_vdb();
    return GridMedium::from_source(OpenVdbMediumSource(file), options);
}

GridMedium read_medium_openvdb(const std::string& path, const MediumOptions& options) {
    VdbReadOptions read;
    read.select = [&](const std::vector<std::string>& names) {
        return GridMedium::grids_needed(options, names);
    };
    // The fallback for what pyre's decoder does not read: files it cannot check either
    // (docs/reliability.md, "Readers").
    read.through_openvdb = true;
    return medium_from_openvdb(read_vdb(path, read), options);
}

GridMedium load_medium(const std::string& path, const MediumOptions& options) {
    return GridMedium::load(path, options, &read_medium_openvdb);
}

}  // namespace pyre
