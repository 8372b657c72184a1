#include "openvdb/decoded_grids.hpp"

#include <cstdint>
#include <cstring>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace pyre::detail {

namespace {

openvdb::Metadata::Ptr decoded_entry(const VdbMetaRecord& record) {
    openvdb::Metadata::Ptr m;
    if (openvdb::Metadata::isRegisteredType(record.type)) {
        m = openvdb::Metadata::createMetadata(record.type);
        // Every registered type but string has the fixed size of its value.
        if (record.type != openvdb::StringMetadata::staticTypeName() && record.bytes.size() != m->size())
            throw std::runtime_error("metadata '" + record.name + "' of type " + record.type + " has " +
                                     std::to_string(record.bytes.size()) + " bytes, not " +
                                     std::to_string(m->size()));
    } else {
        m = std::make_shared<openvdb::UnknownMetadata>(record.type);
    }
    // Metadata::read: the uint32 size, then the value's bytes.
    const auto size = std::uint32_t(record.bytes.size());
    std::string stored(sizeof size, '\0');
    std::memcpy(stored.data(), &size, sizeof size);
    stored += record.bytes;
    std::istringstream is(stored);
    m->read(is);
    if (!is) throw std::runtime_error("metadata '" + record.name + "' of type " + record.type + " is unreadable");
    return m;
}

// The map index → world as OpenVDB's matrix (row vectors: world = index · M).
openvdb::math::Transform::Ptr decoded_transform(const VdbGridInfo& g) {
    const auto& M = g.index_to_world;
    openvdb::Mat4d m = openvdb::Mat4d::identity();
    for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) m(k, r) = M[std::size_t(4 * r + k)];
        m(3, r) = M[std::size_t(4 * r + 3)];
    }
    return openvdb::math::Transform::createLinearTransform(m);
}

template <class GridT>
typename GridT::Ptr decoded_tree(const VdbDecoder& decoder, const VdbGridInfo& info, int components) {
    using ValueT = typename GridT::ValueType;
    using LeafT = typename GridT::TreeType::LeafNodeType;
    const auto as_value = [&](const float* v) {
        if constexpr (std::is_same_v<ValueT, float>) {
            return v[0];
        } else {
            return ValueT(v[0], v[1], v[2]);
        }
    };
    const std::array<float, 3> bg = decoder.background(info);
    const ValueT background = as_value(bg.data());
    auto grid = GridT::create(background);
    for (const VdbTile& tile : decoder.tiles(info)) {
        // Tree::addTile's levels: 1 for a tile of a lowest internal node (8³ voxels), 2
        // of an upper one (128³), 3 of the root (4096³).
        const openvdb::Index level = tile.log2_dim == 3 ? 1 : tile.log2_dim == 7 ? 2 : 3;
        grid->tree().addTile(level, openvdb::Coord(tile.origin[0], tile.origin[1], tile.origin[2]),
                             as_value(tile.value.data()), tile.active);
    }
    // The leaves decoded on all threads, then added to the tree on one.
    std::vector<std::unique_ptr<LeafT>> leaves(decoder.leaf_count(info));
    decoder.for_each_leaf(info, [&](std::size_t i, const VdbLeaf& leaf, const float* values) {
        auto node = std::make_unique<LeafT>(openvdb::Coord(leaf.origin[0], leaf.origin[1], leaf.origin[2]),
                                            background);
        for (openvdb::Index n = 0; n < LeafT::SIZE; ++n) {
            node->setValueOnly(n, as_value(values + std::size_t(n) * std::size_t(components)));
            if (leaf.value_mask[n >> 6] >> (n & 63) & 1) node->setActiveState(n, true);
        }
        leaves[i] = std::move(node);
    });
    for (auto& leaf : leaves) grid->tree().addLeaf(leaf.release());
    return grid;
}

// The grid's name, metadata, transform and storage as the file has them.
void describe(openvdb::GridBase& grid, const VdbGridInfo& info) {
    grid.setTransform(decoded_transform(info));
    grid.insertMeta(*decoded_metadata(info.metadata_records));
    grid.setName(info.name);
    // The flag is a metadata entry of its own: set only when on, as OpenVDB's reader leaves it.
    if (info.half) grid.setSaveFloatAsHalf(true);
}

}  // namespace

openvdb::MetaMap::Ptr decoded_metadata(const VdbMetaRecords& records) {
    auto meta = std::make_shared<openvdb::MetaMap>();
    for (const auto& record : records) meta->insertMeta(record.name, *decoded_entry(record));
    return meta;
}

openvdb::GridBase::Ptr decoded_grid(const VdbDecoder& decoder, const VdbGridInfo& info) {
    openvdb::GridBase::Ptr grid;
    if (info.value_type == "float")
        grid = decoded_tree<openvdb::FloatGrid>(decoder, info, 1);
    else if (info.value_type == "vec3s")
        grid = decoded_tree<openvdb::Vec3SGrid>(decoder, info, 3);
    else
        decoder.tiles(info);  // throws VdbUnsupported naming the value type
    if (!grid) throw VdbUnsupported("grid '" + info.name + "' has value type " + info.value_type);
    // decoded_tree's background() has thrown VdbUnsupported for a map the decoder
    // cannot use, so the transform is one.
    describe(*grid, info);
    return grid;
}

openvdb::GridBase::Ptr decoded_instance(const VdbGridInfo& info, const openvdb::GridBase& parent) {
    openvdb::GridBase::Ptr grid = parent.copyGridWithNewTree();
    grid->clearMetadata();
    grid->setTree(std::const_pointer_cast<openvdb::TreeBase>(parent.constBaseTreePtr()));
    describe(*grid, info);
    return grid;
}

}  // namespace pyre::detail
