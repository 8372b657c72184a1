#pragma once
// Reading OpenVDB files without OpenVDB: the header, metadata, grid descriptors and
// transforms, and the values of float and vec3s grids of the standard 5-4-3 tree,
// read with pread (a file that shrinks meanwhile is an error, not SIGBUS) and decoded
// straight into dense arrays. No tree is built, so a render needs neither OpenVDB's
// start-up (the dynamic loader binds ~69,000 of its symbols) nor the memory of the
// trees.
//
// The format is OpenVDB's (file versions 222 and later, OpenVDB 3 onwards): see
// openvdb/io/Archive.cc (header, descriptors, grid compression), tree/RootNode.h,
// tree/InternalNode.h and tree/LeafNode.h (readTopology, readBuffers) and
// io/Compression.h (readCompressedValues: the per-node metadata byte, selection masks,
// active-mask compression, zip and blosc blocks, half floats).
//
// What it does not read throws VdbUnsupported, so that a caller can fall back to
// OpenVDB: the constructor for a whole file it cannot list (written to a stream, without
// grid offsets; file format versions outside 222-224), active_box and fill for a grid
// it cannot decode (value types other than float and vec3s, trees other than 5-4-3,
// non-linear or degenerate maps, an instance of a grid whose map it cannot skip). Such grids are still listed by grids(), with their metadata.
#include "io/vdb_tree.hpp"

#include <array>
#include <cstddef>
#include <functional>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace pyre::detail {

// A well-formed file that uses something this decoder does not read.
struct VdbUnsupported : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// A metadata value: the scalar types, strings and vec3d (three doubles, as pyre writes
// the simulation domain's corners); monostate for the types not decoded (other vectors,
// matrices, ...).
using VdbMetaValue = std::variant<std::monostate, bool, std::int32_t, std::int64_t, float,
                                  double, std::string, std::array<double, 3>>;
using VdbMetadata = std::vector<std::pair<std::string, VdbMetaValue>>;  // in file order
// One metadata entry as stored, whatever its type: for writers that copy it.
struct VdbMetaRecord {
    std::string name;
    std::string type;   // OpenVDB's typeName(): "float", "vec3i", "mat4d", ...
    std::string bytes;  // its value bytes (Metadata::writeValue)
};
using VdbMetaRecords = std::vector<VdbMetaRecord>;

// Inclusive index-space box; empty when min > max on any axis.
struct VdbIndexBox {
    std::array<int, 3> min{0, 0, 0};
    std::array<int, 3> max{-1, -1, -1};
    bool empty() const { return min[0] > max[0] || min[1] > max[1] || min[2] > max[2]; }
};

struct VdbGridInfo {
    std::string name;        // the grid's name (without the unique-name suffix)
    std::string value_type;  // OpenVDB's valueType(): "float", "vec3s", "double", "int32", ...
    bool half = false;       // values stored as 16-bit floats
    int instance_of = -1;    // an instance: the index in grids() of the grid whose tree it shares
    VdbMetadata metadata;    // the grid's own metadata
    VdbMetaRecords metadata_records;  // the same entries as stored (all types)
    // Any linear map (scale, translation, rotation, shear; OpenVDB's ScaleMap,
    // ScaleTranslateMap, TranslationMap, AffineMap, UnitaryMap and their uniform
    // kinds): world_r = Σ_c M[4r + c]·index_c + M[4r + 3], M row-major 3×4, invertible.
    // The identity for a grid whose map is not linear or is degenerate (active_box and
    // fill throw VdbUnsupported for it).
    std::array<double, 12> index_to_world{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    // The map is diagonal with positive scales: world = world_origin_m + index ⊙
    // voxel_size_m (uniform or not, with or without translation). Then voxel_size_m and
    // world_origin_m hold it; else they keep these defaults, except that a mirrored,
    // zero or non-finite scale is kept as stored in voxel_size_m (so that a caller can
    // name it).
    bool axis_aligned = false;
    std::array<double, 3> voxel_size_m{1.0, 1.0, 1.0};
    std::array<double, 3> world_origin_m{0.0, 0.0, 0.0};
};

class VdbDecoder {
  public:
    // Opens `path` and reads the header, file metadata and every grid's descriptor,
    // metadata and transform. Throws std::runtime_error with the reason (the caller
    // names the file) when it is malformed or truncated, VdbUnsupported as above.
    explicit VdbDecoder(const std::string& path);
    ~VdbDecoder();
    VdbDecoder(const VdbDecoder&) = delete;
    VdbDecoder& operator=(const VdbDecoder&) = delete;

    const VdbMetadata& file_metadata() const;
    const VdbMetaRecords& file_metadata_records() const;
    // In io::File's order: sorted by name (stable), as io::File lists a file with offsets.
    const std::vector<VdbGridInfo>& grids() const;
    // The first grid called `name` (as io::File::readGrid picks), or nullptr.
    const VdbGridInfo* find(const std::string& name) const;

    // The union of the active leaf voxels and active tiles (OpenVDB's
    // evalActiveVoxelBoundingBox). Parses the grid's topology on first use (once per
    // tree; thread safe).
    VdbIndexBox active_box(const VdbGridInfo& grid) const;

    // Every value of `grid` at the index points lo + (x, y, z), 0 <= x < n[0] etc.,
    // written as dst[((z·n[1] + y)·n[0] + x)·stride + offset + c] = scale · value_c
    // (c < 1 for float, < 3 for vec3s): the background where the tree has no node,
    // tile values at every level, and every leaf value, active or not (what OpenVDB's
    // accessor returns). Where the background is +0 (all bits zero), the points outside
    // every leaf whose value is the background are not written: dst is expected zeroed.
    // Leaves are decoded in parallel (OpenMP). Throws VdbUnsupported (see above) and
    // std::runtime_error when the grid's tree is truncated or corrupt.
    void fill(const VdbGridInfo& grid, std::array<int, 3> lo, std::array<int, 3> n, float* dst,
              std::size_t stride, std::size_t offset, float scale) const;

    // The values fill writes, at the index points o + (x, y, z), 0 <= x, y, z < side, of
    // each window origin o in `origins` (multiples of 8; side 9: a brick and the first
    // layer of its +x, +y, +z neighbours), written as
    // dst[((w·side + z)·side + y)·side + x)·stride + offset + c] for window w; points
    // outside `clip` are not written, nor (where the background is +0) points outside
    // every node. Decodes each leaf the windows meet once, in parallel.
    void fill_windows(const VdbGridInfo& grid, const std::vector<std::array<int, 3>>& origins, int side,
                      const VdbIndexBox& clip, float* dst, std::size_t stride, std::size_t offset, float scale) const;

    // Index boxes outside which the tree holds its background: each leaf's 8³ and each
    // tile whose value is not the background. Parses the topology on first use, and
    // throws as active_box does.
    std::vector<VdbIndexBox> node_boxes(const VdbGridInfo& grid) const;

    // The tree's background value (components 1 and 2 are 0 for a float grid): what
    // fill writes where the tree has no node. Parses the topology on first use, and
    // throws as active_box does.
    std::array<float, 3> background(const VdbGridInfo& grid) const;

    // Decodes every block of `grid`'s tree (topology, tile values, every leaf's values:
    // each zip or blosc block inflated and its size checked) and discards the values:
    // the check a file passes before OpenVDB's reader may see it (OpenVDB trusts the
    // sizes in its blocks). Any linear map will do. Throws VdbUnsupported for value
    // types other than float and vec3s and trees other than 5-4-3, std::runtime_error
    // naming the grid and the place when anything is truncated or corrupt.
    void verify(const VdbGridInfo& grid) const;

    // The tree's tiles at every level (only those active or not the background) and
    // its leaf count, for building the tree elsewhere. Parse the topology on first use;
    // any map will do.
    const std::vector<VdbTile>& tiles(const VdbGridInfo& grid) const;
    std::size_t leaf_count(const VdbGridInfo& grid) const;
    // Decodes every leaf of `grid` as verify does and calls visit(i, leaf, values) for
    // leaf i < leaf_count (values: 512 voxels, x-major ((x·8 + y)·8 + z), components
    // floats each), on several threads at once: visit must be thread safe. Throws as
    // verify (an exception from visit too).
    using LeafVisitor = std::function<void(std::size_t index, const VdbLeaf& leaf, const float* values)>;
    void for_each_leaf(const VdbGridInfo& grid, const LeafVisitor& visit) const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// The metadata value of `key`, or nullptr.
const VdbMetaValue* find_meta(const VdbMetadata& metadata, const std::string& key);

}  // namespace pyre::detail
