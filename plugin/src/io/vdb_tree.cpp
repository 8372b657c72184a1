// OpenVDB's node values and tree topology, read in place (see vdb_tree.hpp). Each step
// follows OpenVDB 10's readers: io/Compression.h (readCompressedValues, readData,
// HalfReader), io/Compression.cc (unzipFromStream, bloscFromStream), tree/RootNode.h,
// tree/InternalNode.h and tree/LeafNode.h (readTopology, readBuffers). Values are read
// as little-endian, as OpenVDB writes them on every platform it supports.
#include "io/vdb_tree.hpp"

#include <blosc.h>
#include <zlib.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "VDB files are little-endian; this reader copies their values as they lie");

namespace pyre::detail {

void ByteCursor::truncated() const {
    throw VdbTruncated("truncated in " + where());
}

void ByteCursor::corrupt(const std::string& why) const {
    throw std::runtime_error("corrupt " + where() + ": " + why);
}

float half_to_float(std::uint16_t h) {
    const std::uint32_t sign = std::uint32_t(h >> 15) << 31;
    std::uint32_t exponent = (h >> 10) & 0x1fu;
    std::uint32_t mantissa = h & 0x3ffu;
    std::uint32_t bits;
    if (exponent == 0x1fu) {  // infinity or NaN (payload kept)
        bits = sign | 0x7f800000u | (mantissa << 13);
    } else if (exponent != 0) {  // normal: rebias 15 -> 127
        bits = sign | ((exponent + 112u) << 23) | (mantissa << 13);
    } else if (mantissa == 0) {  // signed zero
        bits = sign;
    } else {              // subnormal half: a normal float
        exponent = 113u;  // 2^-14 as a float exponent, before normalising
        while ((mantissa & 0x400u) == 0) {
            mantissa <<= 1;
            --exponent;
        }
        bits = sign | (exponent << 23) | ((mantissa & 0x3ffu) << 13);
    }
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}

namespace {

// io/Compression.h: what a node's metadata byte says about its inactive values.
enum : std::int8_t {
    kNoMaskOrInactiveVals = 0,     // inactive values are all +background
    kNoMaskAndMinusBg = 1,         // inactive values are all -background
    kNoMaskAndOneInactiveVal = 2,  // inactive values are all one other value
    kMaskAndNoInactiveVals = 3,    // a mask selects between -background and +background
    kMaskAndOneInactiveVal = 4,    // a mask selects between background and one other value
    kMaskAndTwoInactiveVals = 5,   // a mask selects between two non-background values
    kNoMaskAndAllVals = 6,         // every value is stored
};

bool bit_on(const std::uint64_t* words, int i) {
    return (words[i >> 6] >> (i & 63)) & 1u;
}

int count_on(const std::uint64_t* words, int word_count) {
    int n = 0;
    for (int w = 0; w < word_count; ++w) n += __builtin_popcountll(words[w]);
    return n;
}

std::string uncompressed_size_mismatch(std::uint64_t raw, std::size_t nbytes) {
    return "an uncompressed chunk of " + std::to_string(raw) + " bytes where " +
           std::to_string(nbytes) + " were expected";
}

// io::readData's zip/blosc chunk or raw bytes: `nbytes` bytes of values. Returns where
// they lie (in the file or in scratch).
const unsigned char* read_block(ByteCursor& c, std::uint32_t compression, std::size_t nbytes,
                                std::vector<unsigned char>& scratch) {
    if (!(compression & (kVdbCompressBlosc | kVdbCompressZip))) return c.take(nbytes);
    const auto stored = c.read<std::int64_t>();
    if (stored <= 0) {  // the chunk was left uncompressed; -stored is its size
        const std::uint64_t raw = std::uint64_t(0) - std::uint64_t(stored);
        if (raw != nbytes) c.corrupt(uncompressed_size_mismatch(raw, nbytes));
        return c.take(nbytes);
    }
    const unsigned char* src = c.take(static_cast<std::size_t>(stored));
    if (nbytes == 0) return src;
    scratch.resize(nbytes);
    unsigned char* dst = scratch.data();
    if (compression & kVdbCompressBlosc) {  // blosc wins when both flags are set
        std::size_t header_nbytes = 0;
        if (stored < BLOSC_MIN_HEADER_LENGTH ||
            blosc_cbuffer_validate(src, static_cast<std::size_t>(stored), &header_nbytes) != 0 ||
            header_nbytes != nbytes)
            c.corrupt("a blosc chunk that does not hold " + std::to_string(nbytes) + " bytes");
        if (blosc_decompress_ctx(src, dst, nbytes, 1) != static_cast<int>(nbytes))
            c.corrupt("a blosc chunk that does not decompress");
    } else {
        uLongf out = static_cast<uLongf>(nbytes);
        if (uncompress(dst, &out, src, static_cast<uLong>(stored)) != Z_OK || out != nbytes)
            c.corrupt("a zip chunk that does not inflate to " + std::to_string(nbytes) + " bytes");
    }
    return dst;
}

// What io::readCompressedValues reads before the value block.
struct ValuesHeader {
    std::array<float, 3> inactive0, inactive1;
    const unsigned char* selection = nullptr;  // bit i: inactive value 1, else 0
    int stored = 0;                            // values in the block
    std::size_t nbytes = 0;                    // their bytes, decompressed
};

ValuesHeader read_values_header(ByteCursor& c, const VdbValueCoding& coding,
                                const std::uint64_t* value_mask, int count) {
    const int nc = coding.components;
    const auto meta = c.read<std::int8_t>();
    if (meta < kNoMaskOrInactiveVals || meta > kNoMaskAndAllVals)
        c.corrupt("node metadata byte " + std::to_string(int(meta)));

    ValuesHeader h;
    h.inactive0 = h.inactive1 = coding.background;
    if (meta != kNoMaskOrInactiveVals)
        for (int a = 0; a < nc; ++a) h.inactive0[a] = -coding.background[a];
    if (meta == kNoMaskAndOneInactiveVal || meta == kMaskAndOneInactiveVal ||
        meta == kMaskAndTwoInactiveVals) {
        // Inactive values are full floats even in half-float grids.
        for (int a = 0; a < nc; ++a) h.inactive0[a] = c.read<float>();
        if (meta == kMaskAndTwoInactiveVals)
            for (int a = 0; a < nc; ++a) h.inactive1[a] = c.read<float>();
    }
    if (meta == kMaskAndNoInactiveVals || meta == kMaskAndOneInactiveVal ||
        meta == kMaskAndTwoInactiveVals)
        h.selection = c.take(static_cast<std::size_t>(count) / 8);

    // With active-mask compression only the active values are stored.
    h.stored = count;
    if ((coding.compression & kVdbCompressActiveMask) && meta != kNoMaskAndAllVals)
        h.stored = count_on(value_mask, count / 64);
    h.nbytes = static_cast<std::size_t>(h.stored) * nc * (coding.half ? 2 : 4);
    return h;
}

}  // namespace

std::size_t skip_compressed_values(ByteCursor& c, const VdbValueCoding& coding,
                                   const std::uint64_t* value_mask, int count) {
    const ValuesHeader h = read_values_header(c, coding, value_mask, count);
    // HalfReader reads nothing at all for zero values (no chunk header either).
    if (coding.half && h.stored == 0) return 0;
    if (!(coding.compression & (kVdbCompressBlosc | kVdbCompressZip))) return h.nbytes;
    const auto stored = c.read<std::int64_t>();
    if (stored > 0) return static_cast<std::size_t>(stored);
    if (std::uint64_t(0) - std::uint64_t(stored) != h.nbytes)
        c.corrupt(uncompressed_size_mismatch(std::uint64_t(0) - std::uint64_t(stored), h.nbytes));
    return h.nbytes;
}

void read_compressed_values(ByteCursor& c, const VdbValueCoding& coding,
                            const std::uint64_t* value_mask, int count, float* out,
                            VdbScratch& scratch) {
    const int nc = coding.components;
    const ValuesHeader h = read_values_header(c, coding, value_mask, count);
    const int stored = h.stored;
    const std::size_t scalars = static_cast<std::size_t>(stored) * nc;
    // HalfReader reads nothing at all for zero values (no chunk header either).
    const unsigned char* raw = nullptr;
    if (!(coding.half && stored == 0)) raw = read_block(c, coding.compression, h.nbytes, scratch.bytes);

    float* values = out;
    if (stored != count) {
        scratch.values.resize(scalars);
        values = scratch.values.data();
    }
    if (coding.half) {
        for (std::size_t i = 0; i < scalars; ++i) {
            std::uint16_t bits;
            std::memcpy(&bits, raw + 2 * i, 2);
            values[i] = half_to_float(bits);
        }
    } else if (scalars > 0) {
        std::memcpy(values, raw, scalars * 4);
    }
    if (stored == count) return;

    // Restore the inactive values around the stored active ones.
    for (int i = 0, t = 0; i < count; ++i) {
        float* o = out + static_cast<std::size_t>(i) * nc;
        if (bit_on(value_mask, i)) {
            for (int a = 0; a < nc; ++a) o[a] = values[static_cast<std::size_t>(t) * nc + a];
            ++t;
        } else {
            const bool one = h.selection && ((h.selection[i >> 3] >> (i & 7)) & 1u);
            const auto& v = one ? h.inactive1 : h.inactive0;
            for (int a = 0; a < nc; ++a) o[a] = v[a];
        }
    }
}

namespace {

using Coord = std::array<int, 3>;

bool same_value(const float* a, const std::array<float, 3>& b, int nc) {
    return std::memcmp(a, b.data(), sizeof(float) * static_cast<std::size_t>(nc)) == 0;
}

// The child or tile at table offset i of a node with 2^log2 entries per axis, whose
// children span 2^child_total voxels (InternalNode::offsetToGlobalCoord).
Coord entry_origin(const Coord& origin, int log2, int child_total, int i) {
    const int mask = (1 << log2) - 1;
    return {origin[0] + ((i >> (2 * log2)) << child_total),
            origin[1] + (((i >> log2) & mask) << child_total),
            origin[2] + ((i & mask) << child_total)};
}

class TopologyReader {
  public:
    TopologyReader(ByteCursor& c, VdbTree& tree) : c_(c), tree_(tree) {}

    // InternalNode::readTopology for the 32^3 (log2 5) and 16^3 (log2 4) levels;
    // the leaves found are appended to `leaves` in the order their buffers follow.
    void internal_node(const Coord& origin, int log2, std::vector<VdbLeaf>& leaves) {
        const int count = 1 << (3 * log2);
        const int words = count / 64;
        const int child_total = log2 == 5 ? 7 : 3;
        std::vector<std::uint64_t> masks(2 * static_cast<std::size_t>(words));
        std::memcpy(masks.data(), c_.take(masks.size() * 8), masks.size() * 8);
        const std::uint64_t* child_mask = masks.data();
        const std::uint64_t* value_mask = masks.data() + words;

        const int nc = tree_.coding.components;
        values_.resize(static_cast<std::size_t>(count) * nc);
        read_compressed_values(c_, tree_.coding, value_mask, count, values_.data(), scratch_);
        for (int i = 0; i < count; ++i) {
            if (bit_on(child_mask, i)) continue;
            const float* v = values_.data() + static_cast<std::size_t>(i) * nc;
            const bool active = bit_on(value_mask, i);
            if (!active && same_value(v, tree_.coding.background, nc)) continue;
            VdbTile tile{
                entry_origin(origin, log2, child_total, i), child_total, {0, 0, 0}, active};
            std::copy(v, v + nc, tile.value.begin());
            tree_.tiles.push_back(tile);
        }
        for (int w = 0; w < words; ++w) {
            for (std::uint64_t bits = child_mask[w]; bits; bits &= bits - 1) {
                const int i = w * 64 + __builtin_ctzll(bits);
                const Coord child = entry_origin(origin, log2, child_total, i);
                if (log2 == 5) {
                    internal_node(child, 4, leaves);
                } else {  // LeafNode::readTopology: its value mask
                    VdbLeaf leaf{child, {}, 0, 0};
                    std::memcpy(leaf.value_mask.data(), c_.take(64), 64);
                    leaves.push_back(leaf);
                }
            }
        }
    }

  private:
    ByteCursor& c_;
    VdbTree& tree_;
    std::vector<float> values_;  // one node's values (read before its children)
    VdbScratch scratch_;
};

// A root table key: the origin of a 4096^3 entry.
Coord read_root_key(ByteCursor& c) {
    Coord p;
    for (int& v : p) {
        v = c.read<std::int32_t>();
        if (v & ((1 << 12) - 1)) c.corrupt("a root entry at an unaligned origin");
    }
    return p;
}

}  // namespace

VdbTree read_vdb_topology(const unsigned char* data, std::size_t size, VdbValueCoding coding,
                          const std::string& grid, std::size_t* topology_bytes) {
    const std::string topology_where = "grid '" + grid + "' topology";
    ByteCursor c(data, size, 0, topology_where);
    const int nc = coding.components;

    // TreeBase::readTopology: the buffer count (1 since OpenVDB 3), then
    // RootNode::readTopology: background (full floats), tiles, children.
    (void)c.read<std::int32_t>();
    for (int a = 0; a < nc; ++a) coding.background[a] = c.read<float>();
    VdbTree tree;
    tree.coding = coding;
    const auto tile_count = c.read<std::uint32_t>();
    const auto child_count = c.read<std::uint32_t>();
    std::vector<Coord> keys;
    for (std::uint32_t n = 0; n < tile_count; ++n) {
        VdbTile tile{read_root_key(c), 12, {0, 0, 0}, false};
        for (int a = 0; a < nc; ++a) tile.value[a] = c.read<float>();
        tile.active = c.read<std::uint8_t>() != 0;
        keys.push_back(tile.origin);
        if (tile.active || !same_value(tile.value.data(), coding.background, nc))
            tree.tiles.push_back(tile);
    }
    struct RootChild {
        Coord origin;
        std::vector<VdbLeaf> leaves;
    };
    std::vector<RootChild> children;
    TopologyReader reader(c, tree);
    for (std::uint32_t n = 0; n < child_count; ++n) {
        RootChild child{read_root_key(c), {}};
        keys.push_back(child.origin);
        reader.internal_node(child.origin, 5, child.leaves);
        children.push_back(std::move(child));
    }
    std::sort(keys.begin(), keys.end());
    if (std::adjacent_find(keys.begin(), keys.end()) != keys.end())
        c.corrupt("two root entries at one origin");

    // RootNode::readBuffers visits its children in its table's (Coord) order.
    std::sort(children.begin(), children.end(),
              [](const RootChild& a, const RootChild& b) { return a.origin < b.origin; });
    for (auto& child : children)
        tree.leaves.insert(tree.leaves.end(), child.leaves.begin(), child.leaves.end());

    *topology_bytes = c.pos();
    return tree;
}

void locate_vdb_leaves(VdbTree& tree, FileWindow& file, std::size_t pos, std::size_t end,
                       const std::string& grid) {
    const std::string buffers_where = "grid '" + grid + "' leaf buffers";
    // LeafNode::readBuffers: the value mask again (io::File seeks past it and keeps the
    // topology's), then the values. Only each leaf's header is parsed, to find where its
    // values end and the next leaf begins.
    const std::size_t max_header =
        64 + 1 + 2 * 4 * static_cast<std::size_t>(tree.coding.components) + 512 / 8 + 8;
    for (VdbLeaf& leaf : tree.leaves) {
        const std::size_t n = std::min(max_header, end - pos);
        ByteCursor h(file.bytes(pos, n), n, 0, buffers_where);
        h.take(64);
        const std::size_t block = skip_compressed_values(h, tree.coding, leaf.value_mask.data(), 512);
        if (block > end - pos - h.pos()) h.truncated();
        leaf.buffer_pos = pos + 64;
        leaf.buffer_size = h.pos() - 64 + block;
        pos += h.pos() + block;
    }
}

void decode_vdb_leaf(const unsigned char* record, std::size_t record_size,
                     const VdbValueCoding& coding, const VdbLeaf& leaf, float* out,
                     VdbScratch& scratch, const std::string& where) {
    ByteCursor c(record, record_size, 0, where);
    read_compressed_values(c, coding, leaf.value_mask.data(), 512, out, scratch);
}

}  // namespace pyre::detail
