#pragma once
// The trees of OpenVDB files read in place, for vdb_decoder.cpp: a bounds-checked
// cursor over a grid's bytes, OpenVDB's compressed node values
// (io::readCompressedValues) and the topology of a 5-4-3 tree. No OpenVDB header.
#include "io/file_window.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace pyre::detail {

// What ByteCursor throws when a read runs past its bytes: "truncated in <where>".
struct VdbTruncated : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// Reads forwards through bytes [0, size) from `pos`; every read past the end throws
// VdbTruncated. `where` must outlive the cursor.
class ByteCursor {
  public:
    ByteCursor(const unsigned char* data, std::size_t size, std::size_t pos,
               const std::string& where)
        : data_(data), size_(size), pos_(pos), where_(&where) {}

    const unsigned char* take(std::size_t n) {
        if (pos_ > size_ || n > size_ - pos_) truncated();
        const unsigned char* p = data_ + pos_;
        pos_ += n;
        return p;
    }
    template <class T>
    T read() {
        T v;
        std::memcpy(&v, take(sizeof(T)), sizeof(T));
        return v;
    }
    // OpenVDB's io::readString: uint32 length, then the characters.
    std::string read_string() {
        const auto n = read<std::uint32_t>();
        const auto* p = take(n);
        return std::string(reinterpret_cast<const char*>(p), n);
    }
    std::size_t pos() const { return pos_; }
    const std::string& where() const { return *where_; }
    [[noreturn]] void truncated() const;
    [[noreturn]] void corrupt(const std::string& why) const;

  private:
    const unsigned char* data_;
    std::size_t size_;
    std::size_t pos_;
    const std::string* where_;
};

// io::Archive's per-grid compression flags.
inline constexpr std::uint32_t kVdbCompressZip = 0x1;
inline constexpr std::uint32_t kVdbCompressActiveMask = 0x2;
inline constexpr std::uint32_t kVdbCompressBlosc = 0x4;

// How a tree's values are stored: float (1 component) or vec3s (3), as 32- or 16-bit
// floats, with the grid's compression flags.
struct VdbValueCoding {
    int components = 1;
    bool half = false;
    std::uint32_t compression = 0;
    std::array<float, 3> background{0.0f, 0.0f, 0.0f};
};

// One thread's buffers for decoding (reused from node to node).
struct VdbScratch {
    std::vector<unsigned char> bytes;  // decompressed bytes
    std::vector<float> values;         // the stored (active) values before expansion
};

// io::readCompressedValues: the node's metadata byte, inactive values, selection mask
// and value block for `count` values with value mask `value_mask` (count/64 words),
// decoded into out[count·components].
void read_compressed_values(ByteCursor& c, const VdbValueCoding& coding,
                            const std::uint64_t* value_mask, int count, float* out,
                            VdbScratch& scratch);
// The same values' header only: moves the cursor past it and returns the bytes of the
// value block that follow (not read, not decompressed).
std::size_t skip_compressed_values(ByteCursor& c, const VdbValueCoding& coding,
                                   const std::uint64_t* value_mask, int count);

// A constant region: a tile of an internal node (log2_dim 3 or 7) or of the root (12).
struct VdbTile {
    std::array<int, 3> origin;
    int log2_dim;
    std::array<float, 3> value;
    bool active;
};

struct VdbLeaf {
    std::array<int, 3> origin;
    std::array<std::uint64_t, 8> value_mask;  // bit (x << 6) | (y << 3) | z
    std::size_t buffer_pos;                   // its values' metadata byte in the file
    std::size_t buffer_size;                  // the bytes of its values, from there
};

struct VdbTree {
    VdbValueCoding coding;
    std::vector<VdbTile> tiles;   // every level; only those active or not the background
    std::vector<VdbLeaf> leaves;  // in the order of the file's leaf buffers
};

// Reads the topology of a Tree_<float|vec3s>_5_4_3 from data[0, size) (data[0] is its
// int32 buffer count); `coding.background` is read there too. The leaves are not
// located yet. Sets *topology_bytes to the topology's length: the leaf buffers follow
// it. Throws std::runtime_error naming `grid` (VdbTruncated when it runs past `size`).
VdbTree read_vdb_topology(const unsigned char* data, std::size_t size, VdbValueCoding coding,
                          const std::string& grid, std::size_t* topology_bytes);

// Walks the tree's leaf buffers, the file's bytes [pos, end) read through `file`, to
// record where each leaf's values lie (only each leaf's header is parsed). Throws
// std::runtime_error naming `grid`.
void locate_vdb_leaves(VdbTree& tree, FileWindow& file, std::size_t pos, std::size_t end,
                       const std::string& grid);

// The 512 values of `leaf` (x-major, as stored) into out[512·components], from its
// record: the leaf.buffer_size bytes at its buffer_pos.
void decode_vdb_leaf(const unsigned char* record, std::size_t record_size,
                     const VdbValueCoding& coding, const VdbLeaf& leaf, float* out,
                     VdbScratch& scratch, const std::string& where);

// An IEEE 754 binary16 value as float (exact: every half is a float).
float half_to_float(std::uint16_t h);

}  // namespace pyre::detail
