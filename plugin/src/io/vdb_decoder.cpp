// OpenVDB files read without OpenVDB (see vdb_decoder.hpp): the header, metadata, grid
// descriptors and transforms here (after io/Archive.cc, io/GridDescriptor.cc,
// MetaMap::readMeta, math/Maps.h), the trees in vdb_tree.cpp.
#include "io/vdb_decoder.hpp"

#include "io/file_window.hpp"
#include "io/vdb_tree.hpp"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstring>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <stdexcept>

namespace pyre::detail {

namespace {

constexpr std::int64_t kVdbMagic = 0x56444220;
constexpr std::uint32_t kFirstFileVersion = 222;  // per-grid compression, node metadata byte
constexpr std::uint32_t kLastFileVersion = 224;   // what OpenVDB 10 to 12 write
constexpr char kUniqueNameSeparator = '\x1e';     // GridDescriptor's "name\x1eN"
constexpr const char* kHalfFloatSuffix = "_HalfFloat";

struct GridRecord {
    VdbGridInfo info;
    std::string unique_name;
    std::string instance_parent;  // unique name of the grid whose tree this one shares
    std::string tree_type;        // e.g. "Tree_float_5_4_3", without "_HalfFloat"
    std::uint32_t compression = 0;
    std::size_t tree_pos = 0;       // the topology's first byte
    std::size_t end_pos = 0;        // one past the grid's last byte
    bool tree_located = false;      // false when the transform's size is unknown
    std::string transform_problem;  // why the transform is not read; empty when it is
};

// MetaMap::readMeta: int32 count, then name, type name, uint32 size and value bytes.
// Every entry's bytes also go to *records when given.
VdbMetadata read_metadata(ByteCursor& c, VdbMetaRecords* records = nullptr) {
    VdbMetadata out;
    const auto count = c.read<std::uint32_t>();
    for (std::uint32_t i = 0; i < count; ++i) {
        std::string name = c.read_string();
        const std::string type = c.read_string();
        const auto size = c.read<std::uint32_t>();
        const unsigned char* p = c.take(size);
        if (records) records->push_back({name, type, std::string(reinterpret_cast<const char*>(p), size)});
        VdbMetaValue value;
        const auto as = [&](auto v) {
            if (size != sizeof(v)) return;
            std::memcpy(&v, p, sizeof v);
            value = v;
        };
        if (type == "bool" && size == 1) {
            value = p[0] != 0;
        } else if (type == "int32") {
            as(std::int32_t{});
        } else if (type == "int64") {
            as(std::int64_t{});
        } else if (type == "float") {
            as(float{});
        } else if (type == "double") {
            as(double{});
        } else if (type == "string") {
            value = std::string(reinterpret_cast<const char*>(p), size);
        } else if (type == "vec3d") {
            as(std::array<double, 3>{});
        }
        out.emplace_back(std::move(name), std::move(value));
    }
    return out;
}

// "Tree_vec3s_5_4_3" -> "vec3s" (OpenVDB's valueType()); the type itself when it does
// not look like a tree type name.
std::string value_type_of(const std::string& tree_type) {
    if (tree_type.rfind("Tree_", 0) != 0) return tree_type;
    if (tree_type.rfind("Tree_mask_", 0) == 0) return "bool";  // MaskGrid::valueType()
    std::string s = tree_type.substr(5);
    for (;;) {
        const auto sep = s.rfind('_');
        if (sep == std::string::npos || sep + 1 == s.size() ||
            s.find_first_not_of("0123456789", sep + 1) != std::string::npos)
            break;
        s.resize(sep);
    }
    return s.empty() ? tree_type : s;
}

// Value components of the trees decoded: float and vec3s of the 5-4-3 layout.
int components_of(const std::string& tree_type) {
    if (tree_type == "Tree_float_5_4_3") return 1;
    if (tree_type == "Tree_vec3s_5_4_3") return 3;
    return 0;
}

// parse(data, n) over the file's bytes [pos, pos + n), read through `file`: n is first
// at most `guess`, then twice as many while the parse runs past the bytes read
// (VdbTruncated) and [pos, end) goes on. The bytes are valid during the parse only.
template <class Parse>
auto parse_part(FileWindow& file, std::size_t pos, std::size_t end, std::size_t guess,
                Parse&& parse) {
    for (std::size_t n = std::min(guess, end - pos);; n = std::min(2 * n, end - pos)) {
        try {
            return parse(file.bytes(pos, n), n);
        } catch (const VdbTruncated&) {
            if (n == end - pos) throw;
        }
    }
}

std::array<double, 3> read_vec3d(ByteCursor& c) {
    std::array<double, 3> v;
    for (double& x : v) x = c.read<double>();
    return v;
}

// math::Transform::read: the map's type name, then its data (math/Maps.h). Every
// linear map becomes index_to_world; the axis-aligned ones also voxel_size_m and
// world_origin_m. For the others (non-linear maps, degenerate ones) the problem is
// recorded and, where the map's size is known, the tree is still located (tree_pos:
// `base` is the file position of the cursor's byte 0).
void read_transform(ByteCursor& c, std::size_t base, GridRecord& g) {
    const std::string type = c.read_string();
    std::array<double, 3> scale{1.0, 1.0, 1.0}, translation{0.0, 0.0, 0.0};
    bool axis_aligned = true;
    std::array<double, 12>& M = g.info.index_to_world;
    if (type == "ScaleMap" || type == "UniformScaleMap") {
        scale = read_vec3d(c);
        c.take(4 * 24);  // voxel size, inverse scale, 1/scale^2, 1/(2 scale)
    } else if (type == "ScaleTranslateMap" || type == "UniformScaleTranslateMap") {
        translation = read_vec3d(c);
        scale = read_vec3d(c);
        c.take(4 * 24);
    } else if (type == "TranslationMap") {
        translation = read_vec3d(c);
    } else if (type == "AffineMap" || type == "UnitaryMap") {
        // A Mat4d, row-major, applied to row vectors: world = index * M (math/Mat4.h).
        double m[16];
        for (double& x : m) x = c.read<double>();
        axis_aligned = m[1] == 0 && m[2] == 0 && m[4] == 0 && m[6] == 0 && m[8] == 0 && m[9] == 0;
        if (m[3] != 0 || m[7] != 0 || m[11] != 0 || m[15] != 1) {
            g.transform_problem = "has a projective " + type + " (its last column is not 0, 0, 0, 1)";
        } else {
            for (int r = 0; r < 3; ++r)
                for (int k = 0; k < 3; ++k) M[std::size_t(4 * r + k)] = m[4 * k + r];
            for (int r = 0; r < 3; ++r) M[std::size_t(4 * r + 3)] = m[12 + r];
            scale = {m[0], m[5], m[10]};
            translation = {m[12], m[13], m[14]};
        }
    } else {
        g.transform_problem = type == "NonlinearFrustumMap"
                                  ? "has a frustum (non-linear) transform"
                                  : "has a " + type + " transform, not a linear map";
        return;  // its size is unknown: the tree cannot be found
    }
    g.tree_pos = base + c.pos();
    g.tree_located = true;
    if (!g.transform_problem.empty()) return;
    if (axis_aligned) {
        M = {scale[0], 0, 0, translation[0], 0, scale[1], 0, translation[1], 0, 0, scale[2], translation[2]};
        for (int a = 0; a < 3; ++a) {
            if (!(scale[a] > 0.0) || !std::isfinite(scale[a]) || !std::isfinite(translation[a])) {
                g.transform_problem = "has a mirrored, degenerate or non-finite voxel size";
                g.info.voxel_size_m = scale;  // as stored, for the caller's message
                return;
            }
        }
        g.info.axis_aligned = true;
        g.info.voxel_size_m = scale;
        g.info.world_origin_m = translation;
        return;
    }
    // Rotated, sheared or mirrored: the matrix must be finite and invertible.
    const double det = M[0] * (M[5] * M[10] - M[6] * M[9]) - M[1] * (M[4] * M[10] - M[6] * M[8]) +
                       M[2] * (M[4] * M[9] - M[5] * M[8]);
    bool finite = std::isfinite(det);
    for (const double x : M) finite = finite && std::isfinite(x);
    if (!finite || det == 0.0) g.transform_problem = "has a degenerate or non-finite " + type;
}

// The dense destination of VdbDecoder::fill: index points lo + (x, y, z).
struct DenseTarget {
    std::array<int, 3> lo, n;
    float* dst;
    std::size_t stride, offset;
    float scale;
    float* at(std::int64_t x, std::int64_t y, std::int64_t z) const {
        return dst +
               ((std::size_t(z) * std::size_t(n[1]) + std::size_t(y)) * std::size_t(n[0]) +
                std::size_t(x)) *
                   stride +
               offset;
    }
    // The part of the cube [origin, origin + dim) inside the target, in target-local
    // coordinates [b0, b1); false when they do not meet.
    bool clip(const std::array<int, 3>& origin, int dim, std::array<std::int64_t, 3>& b0,
              std::array<std::int64_t, 3>& b1) const {
        for (int k = 0; k < 3; ++k) {
            b0[k] = std::max<std::int64_t>(origin[k], lo[k]) - lo[k];
            b1[k] =
                std::min<std::int64_t>(std::int64_t(origin[k]) + dim, std::int64_t(lo[k]) + n[k]) -
                lo[k];
            if (b0[k] >= b1[k]) return false;
        }
        return true;
    }
};

// scale · value at every point of the local box [b0, b1).
template <int NC>
void fill_box(const DenseTarget& t, const std::array<std::int64_t, 3>& b0,
              const std::array<std::int64_t, 3>& b1, const std::array<float, 3>& value) {
    float v[NC];
    for (int c = 0; c < NC; ++c) v[c] = t.scale * value[c];
    const std::int64_t ny = b1[1] - b0[1], rows = (b1[2] - b0[2]) * ny, nx = b1[0] - b0[0];
#pragma omp parallel for schedule(static) if (rows * nx > 32768)
    for (std::int64_t r = 0; r < rows; ++r) {
        float* p = t.at(b0[0], b0[1] + r % ny, b0[2] + r / ny);
        for (std::int64_t x = 0; x < nx; ++x, p += t.stride)
            for (int c = 0; c < NC; ++c) p[c] = v[c];
    }
}

// A decoded leaf (x-major values) into the target.
template <int NC>
void write_leaf(const DenseTarget& t, const VdbLeaf& leaf, const float* values,
                const std::array<std::int64_t, 3>& b0, const std::array<std::int64_t, 3>& b1) {
    const std::array<std::int64_t, 3> shift{std::int64_t(t.lo[0]) - leaf.origin[0],
                                            std::int64_t(t.lo[1]) - leaf.origin[1],
                                            std::int64_t(t.lo[2]) - leaf.origin[2]};
    for (std::int64_t z = b0[2]; z < b1[2]; ++z) {
        for (std::int64_t y = b0[1]; y < b1[1]; ++y) {
            float* p = t.at(b0[0], y, z);
            const std::int64_t yz = ((y + shift[1]) << 3) | (z + shift[2]);
            for (std::int64_t x = b0[0]; x < b1[0]; ++x, p += t.stride) {
                const float* v = values + (((x + shift[0]) << 6) | yz) * NC;
                for (int c = 0; c < NC; ++c) p[c] = t.scale * v[c];
            }
        }
    }
}

// A tree's leaves by origin (sorted), for fills of small boxes: the leaves a box meets
// are looked up instead of every leaf being tested.
struct LeafIndex {
    std::vector<std::pair<std::array<int, 3>, std::uint32_t>> by_origin;  // (z, y, x) order
    explicit LeafIndex(const VdbTree& tree) {
        by_origin.reserve(tree.leaves.size());
        for (std::size_t i = 0; i < tree.leaves.size(); ++i) {
            const auto& o = tree.leaves[i].origin;
            by_origin.push_back({{o[2], o[1], o[0]}, static_cast<std::uint32_t>(i)});
        }
        std::sort(by_origin.begin(), by_origin.end());
    }
    // The leaf at `origin` (x, y, z; a multiple of 8), or -1.
    long find(const std::array<int, 3>& origin) const {
        const std::array<int, 3> key{origin[2], origin[1], origin[0]};
        const auto it = std::lower_bound(by_origin.begin(), by_origin.end(), key,
                                         [](const auto& entry, const std::array<int, 3>& k) { return entry.first < k; });
        return it != by_origin.end() && it->first == key ? long(it->second) : -1;
    }
};

// The leaves that meet the target: every leaf tested, or, for a box holding fewer leaf
// positions than a quarter of the tree's leaves, those positions looked up.
std::vector<const VdbLeaf*> leaves_meeting(const VdbTree& tree, const LeafIndex& index, const DenseTarget& t) {
    std::vector<const VdbLeaf*> hits;
    std::array<std::int64_t, 3> b0{}, b1{};
    std::int64_t lo[3], hi[3], slots = 1;
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::int64_t(t.lo[a]) & ~std::int64_t(7);
        hi[a] = (std::int64_t(t.lo[a]) + t.n[a] - 1) & ~std::int64_t(7);
        slots *= (hi[a] - lo[a]) / 8 + 1;
    }
    if (slots * 4 >= std::int64_t(tree.leaves.size())) {
        for (const VdbLeaf& leaf : tree.leaves)
            if (t.clip(leaf.origin, 8, b0, b1)) hits.push_back(&leaf);
        return hits;
    }
    for (std::int64_t z = lo[2]; z <= hi[2]; z += 8)
        for (std::int64_t y = lo[1]; y <= hi[1]; y += 8)
            for (std::int64_t x = lo[0]; x <= hi[0]; x += 8) {
                const long i = index.find({int(x), int(y), int(z)});
                if (i >= 0) hits.push_back(&tree.leaves[std::size_t(i)]);
            }
    // In file order: consecutive leaves are read together.
    std::sort(hits.begin(), hits.end());
    return hits;
}

// Decodes `hits` (leaves of `tree`, in file order) on all threads and calls
// visit(leaf, values) for each (values: 512 voxels, x-major, `components` floats each);
// tasks of consecutive leaves, whose records lie one after another in the file, are
// one read each into their thread's window. visit must be thread safe; the first
// failure (a bad record, or an exception from visit) is rethrown.
template <class Visit>
void decode_leaves(const VdbTree& tree, const std::vector<const VdbLeaf*>& hits, int fd, const std::string& grid,
                   Visit&& visit) {
    const std::string where = "grid '" + grid + "' leaf buffers";
    std::string error;
    constexpr std::size_t leaves_per_task = 16;
    const long tasks = static_cast<long>((hits.size() + leaves_per_task - 1) / leaves_per_task);
#pragma omp parallel
    {
        FileWindow file(fd, 0);
        VdbScratch scratch;
        std::vector<float> values(512 * std::size_t(tree.coding.components));
#pragma omp for schedule(dynamic, 1)
        for (long k = 0; k < tasks; ++k) {
            const std::size_t i0 = static_cast<std::size_t>(k) * leaves_per_task;
            const std::size_t i1 = std::min(hits.size(), i0 + leaves_per_task);
            file.set_limit(hits[i1 - 1]->buffer_pos + hits[i1 - 1]->buffer_size);
            try {
                for (std::size_t i = i0; i < i1; ++i) {
                    const VdbLeaf& leaf = *hits[i];
                    decode_vdb_leaf(file.bytes(leaf.buffer_pos, leaf.buffer_size), leaf.buffer_size, tree.coding,
                                    leaf, values.data(), scratch, where);
                    visit(leaf, values.data());
                }
            } catch (const std::exception& e) {
#pragma omp critical(pyre_vdb_decode_error)
                if (error.empty()) error = e.what();
            }
        }
    }
    if (!error.empty()) throw std::runtime_error(error);
}

template <int NC>
void fill_tree(const VdbTree& tree, const LeafIndex& index, const DenseTarget& t, const std::string& grid, int fd) {
    std::array<std::int64_t, 3> b0{}, b1{};
    const auto& bg = tree.coding.background;
    const auto is_background = [&](const std::array<float, 3>& v) {
        return std::memcmp(v.data(), bg.data(), sizeof(float) * NC) == 0;
    };
    // The background where no node is: skipped when it is +0 (dst comes zeroed).
    if (!is_background({0.0f, 0.0f, 0.0f})) {
        const std::array<std::int64_t, 3> zero{0, 0, 0}, all{t.n[0], t.n[1], t.n[2]};
        fill_box<NC>(t, zero, all, bg);
    }
    for (const VdbTile& tile : tree.tiles)
        if (!is_background(tile.value) && t.clip(tile.origin, 1 << tile.log2_dim, b0, b1))
            fill_box<NC>(t, b0, b1, tile.value);

    decode_leaves(tree, leaves_meeting(tree, index, t), fd, grid, [&](const VdbLeaf& leaf, const float* values) {
        std::array<std::int64_t, 3> c0{}, c1{};
        t.clip(leaf.origin, 8, c0, c1);
        write_leaf<NC>(t, leaf, values, c0, c1);
    });
}

// The windows of VdbDecoder::fill_windows: cubes of `side` index points at `origins`
// (multiples of 8), each clipped to `clip`; window w's points at
// dst[(w·side³ + (z·side + y)·side + x)·stride + offset].
struct WindowTargets {
    const std::vector<std::array<int, 3>>& origins;
    int side;
    VdbIndexBox clip;
    float* dst;
    std::size_t stride, offset;
    float scale;
    std::vector<std::pair<std::array<int, 3>, std::uint32_t>> by_origin;  // (z, y, x) order

    WindowTargets(const std::vector<std::array<int, 3>>& o, int side_, const VdbIndexBox& clip_, float* dst_,
                  std::size_t stride_, std::size_t offset_, float scale_)
        : origins(o), side(side_), clip(clip_), dst(dst_), stride(stride_), offset(offset_), scale(scale_) {
        by_origin.reserve(o.size());
        for (std::size_t i = 0; i < o.size(); ++i) by_origin.push_back({{o[i][2], o[i][1], o[i][0]}, std::uint32_t(i)});
        std::sort(by_origin.begin(), by_origin.end());
    }
    long find(const std::array<int, 3>& origin) const {
        const std::array<int, 3> key{origin[2], origin[1], origin[0]};
        const auto it = std::lower_bound(by_origin.begin(), by_origin.end(), key,
                                         [](const auto& e, const std::array<int, 3>& k) { return e.first < k; });
        return it != by_origin.end() && it->first == key ? long(it->second) : -1;
    }
    // Window w as a dense target whose box is the window clipped to `clip` (false when
    // they do not meet); the points outside stay unwritten.
    bool target(std::size_t w, DenseTarget& t) const {
        const std::size_t cube = std::size_t(side) * side * side;
        t = DenseTarget{origins[w], {side, side, side}, dst + w * cube * stride, stride, offset, scale};
        for (int a = 0; a < 3; ++a)
            if (std::int64_t(origins[w][a]) + side - 1 < clip.min[a] || origins[w][a] > clip.max[a]) return false;
        return true;
    }
    // The part of the cube [origin, origin + dim) inside window w and the clip box, in
    // window-local coordinates.
    bool clip_cube(const DenseTarget& t, const std::array<int, 3>& origin, std::int64_t dim,
                   std::array<std::int64_t, 3>& b0, std::array<std::int64_t, 3>& b1) const {
        for (int k = 0; k < 3; ++k) {
            const std::int64_t lo = std::max<std::int64_t>({origin[k], t.lo[k], clip.min[k]});
            const std::int64_t hi =
                std::min<std::int64_t>({std::int64_t(origin[k]) + dim, std::int64_t(t.lo[k]) + t.n[k],
                                        std::int64_t(clip.max[k]) + 1});
            b0[k] = lo - t.lo[k];
            b1[k] = hi - t.lo[k];
            if (b0[k] >= b1[k]) return false;
        }
        return true;
    }
};

template <int NC>
void fill_windows_tree(const VdbTree& tree, const LeafIndex& index, const WindowTargets& w, const std::string& grid,
                       int fd) {
    std::array<std::int64_t, 3> b0{}, b1{};
    const auto& bg = tree.coding.background;
    const auto is_background = [&](const std::array<float, 3>& v) {
        return std::memcmp(v.data(), bg.data(), sizeof(float) * NC) == 0;
    };
    const long windows = long(w.origins.size());
    DenseTarget t{};
    // As fill_tree: the background, then the tiles, then the leaves.
    if (!is_background({0.0f, 0.0f, 0.0f}))
        for (long i = 0; i < windows; ++i)
            if (w.target(std::size_t(i), t) && w.clip_cube(t, t.lo, w.side, b0, b1)) fill_box<NC>(t, b0, b1, bg);
    for (const VdbTile& tile : tree.tiles) {
        if (is_background(tile.value)) continue;
        for (long i = 0; i < windows; ++i)
            if (w.target(std::size_t(i), t) && w.clip_cube(t, tile.origin, std::int64_t(1) << tile.log2_dim, b0, b1))
                fill_box<NC>(t, b0, b1, tile.value);
    }
    // The leaves meeting a window: a window at o (a multiple of 8, side 9) meets the
    // leaves at o + {0, 8} per axis.
    std::vector<std::uint32_t> indices;
    for (const auto& o : w.origins)
        for (int k = 0; k < 8; ++k) {
            const long leaf = index.find({o[0] + ((k & 1) ? 8 : 0), o[1] + ((k & 2) ? 8 : 0), o[2] + ((k & 4) ? 8 : 0)});
            if (leaf >= 0) indices.push_back(std::uint32_t(leaf));
        }
    std::sort(indices.begin(), indices.end());
    indices.erase(std::unique(indices.begin(), indices.end()), indices.end());
    std::vector<const VdbLeaf*> hits;
    hits.reserve(indices.size());
    for (const std::uint32_t i : indices) hits.push_back(&tree.leaves[i]);
    decode_leaves(tree, hits, fd, grid, [&](const VdbLeaf& leaf, const float* values) {
        // Each window point lies in one leaf: no two leaves write the same point.
        std::array<std::int64_t, 3> c0{}, c1{};
        DenseTarget target{};
        for (int n = 0; n < 8; ++n) {
            const long win = w.find({leaf.origin[0] - ((n & 1) ? 8 : 0), leaf.origin[1] - ((n & 2) ? 8 : 0),
                                     leaf.origin[2] - ((n & 4) ? 8 : 0)});
            if (win < 0 || !w.target(std::size_t(win), target) || !w.clip_cube(target, leaf.origin, 8, c0, c1)) continue;
            write_leaf<NC>(target, leaf, values, c0, c1);
        }
    });
}

}  // namespace

// A grid's tree: its topology parsed, its leaf buffers located. Positions are the
// file's.
struct ParsedGrid {
    VdbTree tree;
    std::unique_ptr<LeafIndex> leaf_index;  // built with the tree
};

struct VdbDecoder::Impl {
    explicit Impl(const std::string& path) : file(path) {}

    ReadableFile file;
    VdbMetadata file_metadata;
    VdbMetaRecords file_metadata_records;
    std::vector<GridRecord> records;  // sorted by name (stable), as grids
    std::vector<VdbGridInfo> grids;
    // By record, parsed on first use; one lock per record, so that grids parse in parallel.
    mutable std::vector<std::unique_ptr<ParsedGrid>> trees;
    mutable std::unique_ptr<std::mutex[]> tree_mutexes;

    void read_header();
    const GridRecord& record(const VdbGridInfo& grid) const;
    // need_map: the grid's map must be one this decoder reads (for sampling); without
    // it, any map whose size is known will do (for verify).
    const ParsedGrid& tree(const VdbGridInfo& grid, bool need_map = true) const;
};

void VdbDecoder::Impl::read_header() {
    const std::size_t size = file.size();
    FileWindow window(file.fd(), size, 64 << 10);
    constexpr std::size_t guess = 4096;  // a descriptor, a grid's metadata and transform
    const std::string header_where = "the file header";
    const std::string metadata_where = "the file metadata";
    struct Header {
        bool has_grid_offsets = false;
        VdbMetadata metadata;
        VdbMetaRecords records;
        std::size_t end = 0;
    };
    const Header header = parse_part(window, 0, size, 64 << 10, [&](const unsigned char* p, std::size_t n) {
        ByteCursor c(p, n, 0, header_where);
        if (c.read<std::int64_t>() != kVdbMagic)
            throw std::runtime_error("not a VDB file (no OpenVDB magic number)");
        const auto version = c.read<std::uint32_t>();
        if (version < kFirstFileVersion || version > kLastFileVersion)
            throw VdbUnsupported("file format version " + std::to_string(version) +
                                 " (read: " + std::to_string(kFirstFileVersion) + " to " +
                                 std::to_string(kLastFileVersion) + ")");
        c.take(2 * 4);  // library major and minor version
        Header h;
        h.has_grid_offsets = c.read<std::uint8_t>() != 0;
        c.take(36);  // UUID
        ByteCursor m(p, n, c.pos(), metadata_where);
        h.metadata = read_metadata(m, &h.records);
        h.end = m.pos();
        return h;
    });
    file_metadata = header.metadata;
    file_metadata_records = header.records;
    if (!header.has_grid_offsets) throw VdbUnsupported("a file written to a stream (no grid offsets)");

    const std::string descriptors_where = "the grid descriptors";
    const auto grid_count = parse_part(window, header.end, size, 4, [&](const unsigned char* p, std::size_t n) {
        ByteCursor d(p, n, 0, descriptors_where);
        const auto count = d.read<std::int32_t>();
        if (count < 0) d.corrupt("a negative grid count");
        return count;
    });
    std::size_t descriptor_pos = header.end + 4;
    for (std::int32_t i = 0; i < grid_count; ++i) {
        // GridDescriptor::read, then seekToEnd for the next one.
        const std::size_t start = descriptor_pos;
        GridRecord g = parse_part(window, start, size, guess, [&](const unsigned char* p, std::size_t n) {
            ByteCursor d(p, n, 0, descriptors_where);
            GridRecord r;
            r.unique_name = d.read_string();
            r.info.name = r.unique_name.substr(0, r.unique_name.find(kUniqueNameSeparator));
            r.tree_type = d.read_string();
            const std::string suffix = kHalfFloatSuffix;
            if (r.tree_type.size() > suffix.size() &&
                r.tree_type.compare(r.tree_type.size() - suffix.size(), suffix.size(), suffix) == 0) {
                r.info.half = true;
                r.tree_type.resize(r.tree_type.size() - suffix.size());
            }
            r.info.value_type = value_type_of(r.tree_type);
            r.instance_parent = d.read_string();
            const auto grid_pos = d.read<std::int64_t>();
            (void)d.read<std::int64_t>();  // block position: the buffers follow the topology
            const auto end_pos = d.read<std::int64_t>();
            if (grid_pos < std::int64_t(start + d.pos()) || end_pos < grid_pos ||
                std::uint64_t(end_pos) <= start)
                d.corrupt("grid '" + r.info.name + "' has offsets out of order");
            r.tree_pos = std::size_t(grid_pos);  // the grid's header, for now
            r.end_pos = std::size_t(end_pos);
            return r;
        });
        if (g.end_pos > size)
            throw std::runtime_error("truncated: grid '" + g.info.name + "' ends at byte " +
                                     std::to_string(g.end_pos) + " of a " + std::to_string(size) +
                                     "-byte file");

        // Archive::readGrid: compression flags, metadata, transform; the tree follows.
        const std::string grid_where = "grid '" + g.info.name + "' metadata and transform";
        const std::size_t grid_pos = g.tree_pos;
        g = parse_part(window, grid_pos, g.end_pos, guess, [&](const unsigned char* p, std::size_t n) {
            GridRecord r = g;
            ByteCursor h(p, n, 0, grid_where);
            r.compression = h.read<std::uint32_t>();
            r.info.metadata = read_metadata(h, &r.info.metadata_records);
            // Archive::readGrid removes the delayed-load table; so does this reader.
            r.info.metadata.erase(
                std::remove_if(r.info.metadata.begin(), r.info.metadata.end(),
                               [](const auto& e) { return e.first == "file_delayed_load"; }),
                r.info.metadata.end());
            // ... and the half-float flag, which it turns into the grid's storage setting.
            auto& records = r.info.metadata_records;
            records.erase(std::remove_if(records.begin(), records.end(),
                                         [](const VdbMetaRecord& e) {
                                             return e.name == "file_delayed_load" || e.name == "is_saved_as_half_float";
                                         }),
                          records.end());
            r.tree_pos = 0;
            read_transform(h, grid_pos, r);
            return r;
        });
        descriptor_pos = g.end_pos;
        records.push_back(std::move(g));
    }
    // io::File keeps the descriptors in a multimap by name.
    std::stable_sort(records.begin(), records.end(), [](const GridRecord& a, const GridRecord& b) {
        return a.info.name < b.info.name;
    });
    for (auto& g : records)
        for (std::size_t j = 0; j < records.size() && !g.instance_parent.empty(); ++j)
            if (records[j].unique_name == g.instance_parent && records[j].instance_parent.empty())
                g.info.instance_of = int(j);
    for (const auto& g : records) grids.push_back(g.info);
    trees.resize(records.size());
    tree_mutexes = std::make_unique<std::mutex[]>(records.size());
}

const GridRecord& VdbDecoder::Impl::record(const VdbGridInfo& grid) const {
    if (grids.empty() || &grid < grids.data() || &grid >= grids.data() + grids.size())
        throw std::invalid_argument("grid '" + grid.name + "' is not one of this file's");
    return records[std::size_t(&grid - grids.data())];
}

const ParsedGrid& VdbDecoder::Impl::tree(const VdbGridInfo& grid, bool need_map) const {
    const GridRecord& g = record(grid);
    const std::string name = "grid '" + g.info.name + "'";
    if (!g.transform_problem.empty() && (need_map || !g.tree_located))
        throw VdbUnsupported(name + " " + g.transform_problem);
    const int components = components_of(g.tree_type);
    if (components == 0)
        throw VdbUnsupported(name + " has value type " + g.info.value_type + " (" + g.tree_type +
                             "; read: float and vec3s 5-4-3 trees)");
    std::size_t owner = std::size_t(&g - records.data());
    if (!g.instance_parent.empty()) {  // an instance: the parent's tree (Archive::connectInstance)
        const auto it = std::find_if(records.begin(), records.end(), [&](const GridRecord& r) {
            return r.unique_name == g.instance_parent;
        });
        if (it == records.end() || !it->instance_parent.empty() || it->tree_type != g.tree_type)
            throw std::runtime_error(name + " is an instance of a missing or mismatched grid");
        if (!it->tree_located || (need_map && !it->transform_problem.empty()))
            throw VdbUnsupported(name + " shares the tree of grid '" + it->info.name + "', which " +
                                 it->transform_problem);
        owner = std::size_t(it - records.begin());
    }
    std::lock_guard<std::mutex> lock(tree_mutexes[owner]);
    if (!trees[owner]) {
        const GridRecord& o = records[owner];
        VdbValueCoding coding;
        coding.components = components;
        coding.half = o.info.half;
        coding.compression = o.compression;
        auto parsed = std::make_unique<ParsedGrid>();
        FileWindow window(file.fd(), o.end_pos);
        std::size_t topology_bytes = 0;
        parsed->tree = parse_part(window, o.tree_pos, o.end_pos, std::size_t(1) << 20,
                                  [&](const unsigned char* p, std::size_t n) {
                                      return read_vdb_topology(p, n, coding, o.info.name, &topology_bytes);
                                  });
        locate_vdb_leaves(parsed->tree, window, o.tree_pos + topology_bytes, o.end_pos, o.info.name);
        parsed->leaf_index = std::make_unique<LeafIndex>(parsed->tree);
        trees[owner] = std::move(parsed);
    }
    return *trees[owner];
}

VdbDecoder::VdbDecoder(const std::string& path) : impl_(std::make_unique<Impl>(path)) {
    impl_->read_header();
}

VdbDecoder::~VdbDecoder() = default;

const VdbMetadata& VdbDecoder::file_metadata() const {
    return impl_->file_metadata;
}

const std::vector<VdbGridInfo>& VdbDecoder::grids() const {
    return impl_->grids;
}

const VdbGridInfo* VdbDecoder::find(const std::string& name) const {
    for (const auto& g : impl_->grids)
        if (g.name == name) return &g;
    return nullptr;
}

VdbIndexBox VdbDecoder::active_box(const VdbGridInfo& grid) const {
    const VdbTree& tree = impl_->tree(grid).tree;
    std::array<int, 3> lo{INT_MAX, INT_MAX, INT_MAX}, hi{INT_MIN, INT_MIN, INT_MIN};
    const auto expand = [&](const std::array<int, 3>& a, const std::array<int, 3>& b) {
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], a[k]);
            hi[k] = std::max(hi[k], b[k]);
        }
    };
    for (const VdbLeaf& leaf : tree.leaves) {
        // Word x of the mask holds bits (y << 3) | z.
        int x0 = 8, x1 = -1;
        std::uint64_t yz = 0;
        for (int x = 0; x < 8; ++x) {
            if (!leaf.value_mask[x]) continue;
            x0 = std::min(x0, x);
            x1 = x;
            yz |= leaf.value_mask[x];
        }
        if (x1 < 0) continue;
        int y0 = 8, y1 = -1;
        unsigned z_bits = 0;
        for (int y = 0; y < 8; ++y) {
            const unsigned row = unsigned(yz >> (8 * y)) & 0xffu;
            if (!row) continue;
            y0 = std::min(y0, y);
            y1 = y;
            z_bits |= row;
        }
        const int z0 = __builtin_ctz(z_bits), z1 = 31 - __builtin_clz(z_bits);
        const auto& o = leaf.origin;
        expand({o[0] + x0, o[1] + y0, o[2] + z0}, {o[0] + x1, o[1] + y1, o[2] + z1});
    }
    for (const VdbTile& tile : tree.tiles) {
        if (!tile.active) continue;
        const int d = (1 << tile.log2_dim) - 1;
        const auto& o = tile.origin;
        expand(o, {o[0] + d, o[1] + d, o[2] + d});
    }
    VdbIndexBox box;
    if (hi[0] >= lo[0]) {
        box.min = lo;
        box.max = hi;
    }
    return box;
}

void VdbDecoder::fill(const VdbGridInfo& grid, std::array<int, 3> lo, std::array<int, 3> n,
                      float* dst, std::size_t stride, std::size_t offset, float scale) const {
    const ParsedGrid& parsed = impl_->tree(grid);
    if (n[0] <= 0 || n[1] <= 0 || n[2] <= 0) return;
    const DenseTarget t{lo, n, dst, stride, offset, scale};
    if (parsed.tree.coding.components == 1)
        fill_tree<1>(parsed.tree, *parsed.leaf_index, t, grid.name, impl_->file.fd());
    else
        fill_tree<3>(parsed.tree, *parsed.leaf_index, t, grid.name, impl_->file.fd());
}

void VdbDecoder::fill_windows(const VdbGridInfo& grid, const std::vector<std::array<int, 3>>& origins, int side,
                              const VdbIndexBox& clip, float* dst, std::size_t stride, std::size_t offset,
                              float scale) const {
    for (const auto& o : origins)
        if ((o[0] & 7) || (o[1] & 7) || (o[2] & 7))
            throw std::invalid_argument("fill_windows: window origins must be multiples of 8");
    if (side != 9) throw std::invalid_argument("fill_windows: windows are 9 index points a side");
    const ParsedGrid& parsed = impl_->tree(grid);
    const WindowTargets w(origins, side, clip, dst, stride, offset, scale);
    if (parsed.tree.coding.components == 1)
        fill_windows_tree<1>(parsed.tree, *parsed.leaf_index, w, grid.name, impl_->file.fd());
    else
        fill_windows_tree<3>(parsed.tree, *parsed.leaf_index, w, grid.name, impl_->file.fd());
}

std::array<float, 3> VdbDecoder::background(const VdbGridInfo& grid) const {
    return impl_->tree(grid).tree.coding.background;
}

const VdbMetaRecords& VdbDecoder::file_metadata_records() const {
    return impl_->file_metadata_records;
}

std::vector<VdbIndexBox> VdbDecoder::node_boxes(const VdbGridInfo& grid) const {
    const VdbTree& tree = impl_->tree(grid).tree;
    std::vector<VdbIndexBox> boxes;
    boxes.reserve(tree.leaves.size() + tree.tiles.size());
    const auto cube = [&](const std::array<int, 3>& o, int log2_dim) {
        const std::int64_t d = (std::int64_t(1) << log2_dim) - 1;
        VdbIndexBox b;
        b.min = o;
        for (int a = 0; a < 3; ++a) b.max[a] = int(std::min<std::int64_t>(std::int64_t(o[a]) + d, INT32_MAX));
        boxes.push_back(b);
    };
    const auto& bg = tree.coding.background;
    for (const VdbTile& tile : tree.tiles)
        if (std::memcmp(tile.value.data(), bg.data(), sizeof(float) * std::size_t(tree.coding.components)) != 0)
            cube(tile.origin, tile.log2_dim);
    for (const VdbLeaf& leaf : tree.leaves) cube(leaf.origin, 3);
    return boxes;
}

const std::vector<VdbTile>& VdbDecoder::tiles(const VdbGridInfo& grid) const {
    return impl_->tree(grid, /*need_map=*/false).tree.tiles;
}

std::size_t VdbDecoder::leaf_count(const VdbGridInfo& grid) const {
    return impl_->tree(grid, /*need_map=*/false).tree.leaves.size();
}

void VdbDecoder::for_each_leaf(const VdbGridInfo& grid, const LeafVisitor& visit) const {
    const VdbTree& tree = impl_->tree(grid, /*need_map=*/false).tree;
    std::vector<const VdbLeaf*> all;
    all.reserve(tree.leaves.size());
    for (const VdbLeaf& leaf : tree.leaves) all.push_back(&leaf);
    decode_leaves(tree, all, impl_->file.fd(), grid.name, [&](const VdbLeaf& leaf, const float* values) {
        if (visit) visit(std::size_t(&leaf - tree.leaves.data()), leaf, values);
    });
}

void VdbDecoder::verify(const VdbGridInfo& grid) const { for_each_leaf(grid, {}); }

const VdbMetaValue* find_meta(const VdbMetadata& metadata, const std::string& key) {
    for (const auto& [name, value] : metadata)
        if (name == key) return &value;
    return nullptr;
}

}  // namespace pyre::detail
