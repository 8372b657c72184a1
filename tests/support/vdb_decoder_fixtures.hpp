#pragma once
// Fixtures of the VDB decoder tests: grids that give every node metadata case, files
// written and read back by OpenVDB, and VdbDecoder::fill compared voxel by voxel with
// OpenVDB's accessor.
#include "io/vdb_decoder.hpp"

#include "support/scratch_dir.hpp"

#include <catch2/catch.hpp>

#include <openvdb/io/Compression.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

namespace pyre::test::vdb {

using pyre::detail::VdbDecoder;
using pyre::detail::VdbGridInfo;
using pyre::detail::VdbIndexBox;
using pyre::detail::VdbMetaValue;
using pyre::detail::VdbUnsupported;
namespace fs = std::filesystem;
using openvdb::Coord;

inline constexpr float kScale = 0.5f;                    // fill's scale factor in every comparison
inline constexpr std::uint32_t kSentinel = 0x7fc0beefu;  // a NaN that no grid holds

inline fs::path scratch(const std::string& name) {
    openvdb::initialize();
    return pyre::test::scratch_dir("vdb_decoder_" + name);
}

inline std::string file_bytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::string bytes(fs::file_size(path), '\0');
    in.read(bytes.data(), std::streamsize(bytes.size()));
    return bytes;
}

inline std::uint32_t bits_of(float f) {
    std::uint32_t b;
    std::memcpy(&b, &f, 4);
    return b;
}

// A float grid whose leaves between them give every node metadata case (0-6) of
// io::writeCompressedValues, with tiles at the two internal levels and the root.
inline openvdb::FloatGrid::Ptr make_float_grid(float bg) {
    auto grid = openvdb::FloatGrid::create(bg);
    grid->setName("flame");
    auto acc = grid->getAccessor();
    const float other[3] = {7.0f, 5.0f, 6.0f};
    // Leaf k at origin (8k - 24, -16, 8): a few active voxels and inactive values that
    // make case k.
    for (int k = 0; k < 7; ++k) {
        const Coord o(8 * k - 24, -16, 8);
        for (int i = 0; i < 512; ++i) {
            const Coord p = o + Coord(i >> 6, (i >> 3) & 7, i & 7);
            const bool active = (i % 5) == 0;
            float inactive = bg;
            switch (k) {
                case 0:
                    inactive = bg;
                    break;
                case 1:
                    inactive = -bg;
                    break;
                case 2:
                    inactive = other[0];
                    break;
                case 3:
                    inactive = (i & 1) ? -bg : bg;
                    break;
                case 4:
                    inactive = (i & 1) ? other[0] : bg;
                    break;
                case 5:
                    inactive = (i & 1) ? other[1] : other[2];
                    break;
                case 6:
                    inactive = other[i % 3];
                    break;
            }
            if (active)
                acc.setValueOn(p, 0.25f * float(i) - 40.0f + float(k));
            else
                acc.setValueOff(p, inactive);
        }
    }
    // A fully active leaf and a leaf with no active voxel (nothing stored under
    // active-mask compression), at negative coordinates.
    for (int i = 0; i < 512; ++i) {
        acc.setValueOn(Coord(-40, -40, -40) + Coord(i >> 6, (i >> 3) & 7, i & 7), 1e-3f * float(i));
        acc.setValueOff(Coord(-48, 16, -8) + Coord(i >> 6, (i >> 3) & 7, i & 7), other[0]);
    }
    // Tiles: 8^3 in a lower internal node (active and not), 128^3 in an upper internal
    // node and 4096^3 at the root (inactive, off the active box).
    grid->tree().addTile(1, Coord(16, 16, 16), 11.0f, true);
    grid->tree().addTile(1, Coord(-32, 8, 0), 12.0f, false);
    grid->tree().addTile(2, Coord(-384, 0, 0), 13.0f, false);
    grid->tree().addTile(3, Coord(-8192, 0, 0), 14.0f, false);
    return grid;
}

inline openvdb::Vec3SGrid::Ptr make_vec3_grid(const openvdb::Vec3s& bg) {
    auto grid = openvdb::Vec3SGrid::create(bg);
    grid->setName("emission");
    auto acc = grid->getAccessor();
    for (int k = 0; k < 3; ++k) {
        const Coord o(-8 + 8 * k, 8 * k, -16);
        for (int i = 0; i < 512; ++i) {
            const Coord p = o + Coord(i >> 6, (i >> 3) & 7, i & 7);
            if (i % 3 == 0)
                acc.setValueOn(p, openvdb::Vec3s(float(i), -0.5f * float(i), float(k)));
            else if (k == 1)
                acc.setValueOff(p, (i & 1) ? -bg : bg);
            else if (k == 2)
                acc.setValueOff(p, openvdb::Vec3s(float(i % 4), 1, 2));
        }
    }
    grid->tree().addTile(1, Coord(32, 32, 32), openvdb::Vec3s(1, 2, 3), true);
    return grid;
}

// The node metadata cases io::writeCompressedValues picks for the leaves of `grid`.
inline std::set<int> leaf_metadata_cases(const openvdb::FloatGrid& grid) {
    std::set<int> cases;
    using MaskT = openvdb::FloatTree::LeafNodeType::NodeMaskType;
    for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
        openvdb::io::MaskCompress<float, MaskT> mc(leaf->getValueMask(), MaskT(),
                                                   leaf->buffer().data(), grid.background());
        cases.insert(int(mc.metadata));
    }
    return cases;
}

inline void write_vdb(const fs::path& path, const openvdb::GridPtrVec& grids,
                      std::uint32_t compression,
                      const openvdb::MetaMap& meta = openvdb::MetaMap()) {
    openvdb::io::File file(path.string());
    file.setCompression(compression);
    file.write(grids, meta);
    file.close();
}

// Every grid of `path` as OpenVDB reads it, in io::File's order.
inline openvdb::GridPtrVec read_back(const fs::path& path) {
    openvdb::io::File file(path.string());
    file.open();
    auto grids = file.getGrids();
    file.close();
    return *grids;
}

inline VdbIndexBox widened(const VdbIndexBox& b, int by) {
    VdbIndexBox w = b;
    for (int a = 0; a < 3; ++a) {
        w.min[a] -= by;
        w.max[a] += by;
    }
    return w;
}

struct Vec1 {  // a float seen as a vector of one component, for compare_fill
    float x;
    float& operator[](int) { return x; }
    const float& operator[](int) const { return x; }
};

// fill over `box` (stride nc + 2, offset 1, dst pre-filled with the sentinel) against
// OpenVDB's accessor, bitwise. The sentinel must survive exactly where the contract
// says nothing is written: no leaf there, the value is the background and it is +0.
template <typename GridT>
inline void compare_fill(const VdbDecoder& decoder, const VdbGridInfo& info, const GridT& grid,
                         const VdbIndexBox& box) {
    using ValueT = typename GridT::ValueType;
    constexpr int nc = int(sizeof(ValueT) / sizeof(float));
    const std::array<int, 3> n{box.max[0] - box.min[0] + 1, box.max[1] - box.min[1] + 1,
                               box.max[2] - box.min[2] + 1};
    const std::size_t stride = nc + 2, offset = 1;
    std::vector<float> dst(static_cast<std::size_t>(n[0]) * n[1] * n[2] * stride);
    for (float& v : dst) std::memcpy(&v, &kSentinel, 4);
    decoder.fill(info, box.min, n, dst.data(), stride, offset, kScale);

    const ValueT bg = grid.background();
    const float* bgc = reinterpret_cast<const float*>(&bg);
    const bool zero_bg = std::all_of(bgc, bgc + nc, [](float c) { return bits_of(c) == 0; });
    auto acc = grid.getConstAccessor();
    std::size_t mismatches = 0, unwritten = 0;
    for (int z = 0; z < n[2]; ++z)
        for (int y = 0; y < n[1]; ++y)
            for (int x = 0; x < n[0]; ++x) {
                const Coord ijk(box.min[0] + x, box.min[1] + y, box.min[2] + z);
                const ValueT v = acc.getValue(ijk);
                const float* c = reinterpret_cast<const float*>(&v);
                const bool skipped = zero_bg && !grid.tree().probeConstLeaf(ijk) &&
                                     std::memcmp(&v, &bg, sizeof v) == 0;
                unwritten += skipped;
                const float* d = dst.data() + ((std::size_t(z) * n[1] + y) * n[0] + x) * stride;
                for (std::size_t s = 0; s < stride; ++s) {
                    const bool value_slot = s >= offset && s < offset + nc;
                    const std::uint32_t want =
                        value_slot && !skipped ? bits_of(kScale * c[s - offset]) : kSentinel;
                    if (bits_of(d[s]) != want && mismatches++ < 5)
                        FAIL_CHECK("grid '" << info.name << "' at " << ijk << " slot " << s << ": "
                                            << d[s] << ", OpenVDB " << c[0]);
                }
            }
    CHECK(mismatches == 0);
    if (!zero_bg) CHECK(unwritten == 0);
}

template <typename GridT>
inline void compare_grid(const VdbDecoder& decoder, const VdbGridInfo& info, const GridT& grid) {
    const openvdb::CoordBBox expected = grid.evalActiveVoxelBoundingBox();
    const VdbIndexBox box = decoder.active_box(info);
    REQUIRE(box.empty() == expected.empty());
    if (!box.empty()) {
        CHECK(box.min ==
              std::array<int, 3>{expected.min().x(), expected.min().y(), expected.min().z()});
        CHECK(box.max ==
              std::array<int, 3>{expected.max().x(), expected.max().y(), expected.max().z()});
    }
    compare_fill(decoder, info, grid, widened(box, 10));
}

// float grids wrapped so that compare_fill indexes their values.
struct FloatView {
    using ValueType = Vec1;
    const openvdb::FloatGrid& g;
    Vec1 background() const { return {g.background()}; }
    const openvdb::FloatTree& tree() const { return g.tree(); }
    struct Accessor {
        openvdb::FloatGrid::ConstAccessor a;
        Vec1 getValue(const Coord& c) { return {a.getValue(c)}; }
    };
    Accessor getConstAccessor() const { return {g.getConstAccessor()}; }
    openvdb::CoordBBox evalActiveVoxelBoundingBox() const { return g.evalActiveVoxelBoundingBox(); }
};

inline void compare_float(const VdbDecoder& d, const VdbGridInfo& info,
                          const openvdb::FloatGrid& g) {
    compare_grid(d, info, FloatView{g});
}
inline void compare_float_box(const VdbDecoder& d, const VdbGridInfo& info,
                              const openvdb::FloatGrid& g, const VdbIndexBox& box) {
    compare_fill(d, info, FloatView{g}, box);
}

inline VdbIndexBox box_of(Coord lo, Coord hi) {
    VdbIndexBox b;
    b.min = {lo.x(), lo.y(), lo.z()};
    b.max = {hi.x(), hi.y(), hi.z()};
    return b;
}

// The decoded value holds a T equal to OpenVDB's metadata value of type MetaT.
template <class T, class MetaT>
bool same_typed_meta(const VdbMetaValue& v, const openvdb::Metadata& m) {
    return std::holds_alternative<T>(v) && std::get<T>(v) == static_cast<const MetaT&>(m).value();
}

// The decoded value of a metadata entry equals OpenVDB's, type and all.
inline bool same_meta(const VdbMetaValue& v, const openvdb::Metadata& m) {
    const std::string type = m.typeName();
    if (type == "bool") return same_typed_meta<bool, openvdb::BoolMetadata>(v, m);
    if (type == "int32") return same_typed_meta<std::int32_t, openvdb::Int32Metadata>(v, m);
    if (type == "int64") return same_typed_meta<std::int64_t, openvdb::Int64Metadata>(v, m);
    if (type == "float")  // bit for bit (-0 and NaN payloads too)
        return std::holds_alternative<float>(v) &&
               bits_of(std::get<float>(v)) ==
                   bits_of(static_cast<const openvdb::FloatMetadata&>(m).value());
    if (type == "double") return same_typed_meta<double, openvdb::DoubleMetadata>(v, m);
    if (type == "string") return same_typed_meta<std::string, openvdb::StringMetadata>(v, m);
    if (type == "vec3d") {
        const openvdb::Vec3d& e = static_cast<const openvdb::Vec3DMetadata&>(m).value();
        return std::holds_alternative<std::array<double, 3>>(v) &&
               std::get<std::array<double, 3>>(v) == std::array<double, 3>{e[0], e[1], e[2]};
    }
    return std::holds_alternative<std::monostate>(v);  // other vectors, matrices, ...
}

// Every entry of OpenVDB's map is in the decoder's list with the same value, and
// nothing else is.
inline void compare_metadata(const pyre::detail::VdbMetadata& decoded,
                             const openvdb::MetaMap& expected) {
    CHECK(decoded.size() == expected.metaCount());
    for (auto it = expected.beginMeta(); it != expected.endMeta(); ++it) {
        INFO("metadata '" << it->first << "' of type " << it->second->typeName());
        const VdbMetaValue* v = pyre::detail::find_meta(decoded, it->first);
        REQUIRE(v);
        CHECK(same_meta(*v, *it->second));
    }
}

inline void add_meta(openvdb::MetaMap& m, const std::string& prefix) {
    m.insertMeta(prefix + "_bool", openvdb::BoolMetadata(true));
    m.insertMeta(prefix + "_int32", openvdb::Int32Metadata(-123456));
    m.insertMeta(prefix + "_int64", openvdb::Int64Metadata(std::int64_t(1) << 40));
    m.insertMeta(prefix + "_float", openvdb::FloatMetadata(0.1f));
    m.insertMeta(prefix + "_double", openvdb::DoubleMetadata(-2.5e-300));
    m.insertMeta(prefix + "_string", openvdb::StringMetadata("black-body K"));
    m.insertMeta(prefix + "_vec3s", openvdb::Vec3SMetadata(openvdb::Vec3s(1, 2, 3)));
    m.insertMeta(prefix + "_vec3d", openvdb::Vec3DMetadata(openvdb::Vec3d(-0.5, 1e-300, 2.25)));
}

}  // namespace pyre::test::vdb
