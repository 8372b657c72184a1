#include "medium/sparse_lattice.hpp"

#include "pyre/core/error.hpp"
#include "pyre/core/page_memory.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace pyre::detail {

namespace {

constexpr int B = SparseLattice::brick_voxels;
constexpr int S = SparseLattice::stored_side;

// Floor division by a power of two for any sign.
int floor_shift(int v, int shift) { return v >= 0 ? v >> shift : -((-v - 1) >> shift) - 1; }

}  // namespace

std::uint64_t SparseLattice::bytes() const {
    std::uint64_t b = 0;
    for (const LatticeData& slab : slabs) b += slab.capacity() * sizeof(float);
    b += brick_max_sigma_a.capacity() * sizeof(float) + brick_emits.capacity() + brick_ptr.capacity() * sizeof(float*);
    b += nodes.capacity() * sizeof(Node) + node_table.capacity() * sizeof(std::uint32_t);
    b += node_of.size() * (sizeof(std::uint64_t) + sizeof(std::uint32_t) + 2 * sizeof(void*)) +
         node_of.bucket_count() * sizeof(void*);
    return b;
}

SparseLatticeBuilder::SparseLatticeBuilder(int nx, int ny, int nz, int channel_count, double voxel_size_m,
                                           const Vec3& world_origin, const std::array<int, 3>& index_min) {
    // Node coordinates are packed in 21 bits: at most 2²⁸ voxels along an axis.
    constexpr long max_side = 1L << (21 + SparseLattice::log2_node + SparseLattice::log2_brick);
    if (long(nx) + B > max_side || long(ny) + B > max_side || long(nz) + B > max_side)
        throw Error(ErrorKind::InvalidArgument, "the sparse lattice holds at most 2^28 voxels along an axis");
    L_.nx = nx;
    L_.ny = ny;
    L_.nz = nz;
    L_.channel_count = channel_count;
    L_.voxel_size_m = voxel_size_m;
    L_.world_origin = world_origin;
    for (int a = 0; a < 3; ++a) L_.align[a] = index_min[a] - floor_shift(index_min[a], SparseLattice::log2_brick) * B;
    const std::uint32_t zero = new_brick();  // SparseLattice::zero_brick
    std::fill_n(L_.brick_ptr[zero], L_.brick_floats(), 0.0f);
    L_.brick_max_sigma_a[zero] = 0.0f;
    L_.brick_emits[zero] = 0;
}

std::uint32_t SparseLatticeBuilder::new_brick() {
    const std::size_t b = L_.brick_count++;
    if (slab_free_ == 0) {
        const std::size_t brick_bytes = L_.brick_floats() * sizeof(float);
        const std::size_t bricks = std::clamp<std::size_t>(b, SparseLattice::first_slab_bricks,
                                                           std::max<std::size_t>(1, SparseLattice::max_slab_bytes / brick_bytes));
        L_.slabs.emplace_back();
        L_.slabs.back().resize(bricks * L_.brick_floats());  // uninitialised
        prefault_huge_pages(L_.slabs.back().data(), bricks * brick_bytes);
        slab_next_ = L_.slabs.back().data();
        slab_free_ = bricks;
    }
    L_.brick_ptr.push_back(slab_next_);
    slab_next_ += L_.brick_floats();
    --slab_free_;
    L_.brick_max_sigma_a.push_back(0.0f);
    L_.brick_emits.push_back(0);
    return static_cast<std::uint32_t>(b);
}

SparseLattice::Node& SparseLatticeBuilder::node_for(int bx, int by, int bz) {
    const int k = SparseLattice::log2_node;
    const std::uint64_t key = SparseLattice::node_key(bx >> k, by >> k, bz >> k);
    const auto found = L_.node_of.find(key);
    if (found != L_.node_of.end()) return L_.nodes[found->second];
    L_.node_of.emplace(key, static_cast<std::uint32_t>(L_.nodes.size()));
    L_.nodes.emplace_back();
    SparseLattice::Node& node = L_.nodes.back();
    node.coords = {bx >> k, by >> k, bz >> k};
    node.bricks.fill(SparseLattice::zero_brick);
    return node;
}

std::vector<SparseLatticeBuilder::Block> SparseLatticeBuilder::blocks_covering(
    const std::vector<VdbIndexBox>& boxes) const {
    constexpr int brick_shift = SparseLattice::log2_brick;
    constexpr int block_shift = log2_block_bricks;
    const int n[3] = {L_.nx, L_.ny, L_.nz};
    // Brick coordinates of the box's last voxel, per axis.
    int last_brick[3];
    for (int a = 0; a < 3; ++a) last_brick[a] = (n[a] - 1 + L_.align[a]) >> brick_shift;
    std::vector<std::uint64_t> keys;
    for (const VdbIndexBox& box : boxes) {
        int k0[3], k1[3];
        bool inside = true;
        for (int a = 0; a < 3; ++a) {
            const int lo = std::max(box.min[a], 0), hi = std::min(box.max[a], n[a] - 1);
            if (lo > hi) inside = false;
            // A voxel at brick coordinate g is stored in brick g >> 3 and in the +1 layer
            // of brick (g − 1) >> 3.
            k0[a] = std::max(0, (lo + L_.align[a] - 1) >> brick_shift);
            k1[a] = std::min(last_brick[a], (hi + L_.align[a]) >> brick_shift);
            k0[a] >>= block_shift;
            k1[a] >>= block_shift;
        }
        if (!inside) continue;
        const double count = double(k1[0] - k0[0] + 1) * double(k1[1] - k0[1] + 1) * double(k1[2] - k0[2] + 1);
        if (double(keys.size()) + count > double(max_blocks))
            throw std::length_error("more than " + std::to_string(max_blocks) + " blocks");
        for (int z = k0[2]; z <= k1[2]; ++z)
            for (int y = k0[1]; y <= k1[1]; ++y)
                for (int x = k0[0]; x <= k1[0]; ++x) keys.push_back(SparseLattice::node_key(x, y, z));
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    std::vector<Block> blocks;
    blocks.reserve(keys.size());
    for (const std::uint64_t key : keys) {
        const int k[3] = {int(key & 0x1FFFFF), int((key >> 21) & 0x1FFFFF), int(key >> 42)};
        Block b;
        for (int a = 0; a < 3; ++a) {
            const int lo = std::max(0, k[a] * block_voxels - L_.align[a]);
            const int hi = std::min(n[a] - 1, k[a] * block_voxels + block_voxels - L_.align[a]);
            b.lo[a] = lo;
            b.n[a] = hi - lo + 1;
        }
        blocks.push_back(b);
    }
    return blocks;
}

bool SparseLatticeBuilder::brick_range(const VdbIndexBox& box, std::array<int, 6>& r) const {
    const int n[3] = {L_.nx, L_.ny, L_.nz};
    constexpr int shift = SparseLattice::log2_brick;
    for (int a = 0; a < 3; ++a) {
        const int lo = std::max(box.min[a], 0), hi = std::min(box.max[a], n[a] - 1);
        if (lo > hi) return false;
        r[a] = std::max(0, (lo + L_.align[a] - 1) >> shift);
        r[3 + a] = (hi + L_.align[a]) >> shift;
    }
    return true;
}

double SparseLatticeBuilder::candidate_count(const std::vector<VdbIndexBox>& boxes) const {
    double total = 0.0, box_bricks = 1.0;
    for (int a = 0; a < 3; ++a) box_bricks *= double(((a == 0 ? L_.nx : a == 1 ? L_.ny : L_.nz) - 1 + L_.align[a]) / B + 1);
    for (const VdbIndexBox& box : boxes) {
        std::array<int, 6> r{};
        if (brick_range(box, r)) total += double(r[3] - r[0] + 1) * double(r[4] - r[1] + 1) * double(r[5] - r[2] + 1);
    }
    return std::min(total, box_bricks);
}

std::vector<std::array<int, 3>> SparseLatticeBuilder::candidate_bricks(const std::vector<VdbIndexBox>& boxes,
                                                                       std::uint64_t max_count) const {
    // Per box, the bricks whose 9³ voxels meet it (brick_range).
    std::vector<std::array<int, 6>> ranges;
    double total = 0.0;
    for (const VdbIndexBox& box : boxes) {
        std::array<int, 6> r{};
        if (!brick_range(box, r)) continue;
        total += double(r[3] - r[0] + 1) * double(r[4] - r[1] + 1) * double(r[5] - r[2] + 1);
        if (total > double(max_count)) throw std::length_error("more than " + std::to_string(max_count) + " bricks");
        ranges.push_back(r);
    }
    std::vector<std::array<int, 3>> bricks;  // (z, y, x) while sorting
    bricks.reserve(static_cast<std::size_t>(total));
    for (const auto& r : ranges)
        for (int z = r[2]; z <= r[5]; ++z)
            for (int y = r[1]; y <= r[4]; ++y)
                for (int x = r[0]; x <= r[3]; ++x) bricks.push_back({z, y, x});
    std::sort(bricks.begin(), bricks.end());
    bricks.erase(std::unique(bricks.begin(), bricks.end()), bricks.end());
    for (auto& b : bricks) std::swap(b[0], b[2]);  // (x, y, z)
    return bricks;
}

std::array<int, 3> SparseLatticeBuilder::brick_first_voxel(const std::array<int, 3>& brick) const {
    return {brick[0] * B - L_.align[0], brick[1] * B - L_.align[1], brick[2] * B - L_.align[2]};
}

void SparseLatticeBuilder::add_block(const Block& block, const float* values) {
    const int nc = L_.channel_count;
    // The bricks whose lower corner lies in the block (not in its extra layers), each
    // window gathered from the block (0 outside it: outside the box), then stored.
    int k0[3], k1[3];
    for (int a = 0; a < 3; ++a) {
        const int n_axis = a == 0 ? L_.nx : (a == 1 ? L_.ny : L_.nz);
        k0[a] = (block.lo[a] + L_.align[a]) >> SparseLattice::log2_brick;
        const int own_last = std::min(block.lo[a] + block.n[a] - 1, n_axis - 1) + L_.align[a];
        const int g_end = ((k0[a] + block_voxels / B) << SparseLattice::log2_brick) - 1;
        k1[a] = std::min(own_last, g_end) >> SparseLattice::log2_brick;
    }
    std::vector<std::array<int, 3>> bricks;
    for (int z = k0[2]; z <= k1[2]; ++z)
        for (int y = k0[1]; y <= k1[1]; ++y)
            for (int x = k0[0]; x <= k1[0]; ++x) bricks.push_back({x, y, z});
    const std::size_t sy = std::size_t(nc) * std::size_t(block.n[0]), sz = sy * std::size_t(block.n[1]);
    const std::size_t window = std::size_t(SparseLattice::stored_voxels) * std::size_t(nc);
    std::vector<float> windows(bricks.size() * window, 0.0f);
    const long count = long(bricks.size());
#pragma omp parallel for schedule(dynamic, 8)
    for (long i = 0; i < count; ++i) {
        const std::array<int, 3> v0 = brick_first_voxel(bricks[std::size_t(i)]);
        int lo[3], hi[3];  // the window's voxels inside the block, window-local [lo, hi)
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::max(0, block.lo[a] - v0[a]);
            hi[a] = std::min(S, block.lo[a] + block.n[a] - v0[a]);
        }
        float* out = windows.data() + std::size_t(i) * window;
        for (int z = lo[2]; z < hi[2]; ++z)
            for (int y = lo[1]; y < hi[1]; ++y) {
                if (lo[0] >= hi[0]) continue;
                const float* row = values + std::size_t(v0[2] + z - block.lo[2]) * sz +
                                   std::size_t(v0[1] + y - block.lo[1]) * sy +
                                   std::size_t(v0[0] + lo[0] - block.lo[0]) * std::size_t(nc);
                std::memcpy(out + (std::size_t(z * S + y) * S + std::size_t(lo[0])) * std::size_t(nc), row,
                            sizeof(float) * std::size_t(hi[0] - lo[0]) * std::size_t(nc));
            }
    }
    add_windows(bricks, windows.data());
}

void SparseLatticeBuilder::add_windows(const std::vector<std::array<int, 3>>& bricks, const float* windows) {
    const int nc = L_.channel_count;
    const std::size_t window = std::size_t(SparseLattice::stored_voxels) * std::size_t(nc);
    const long count = long(bricks.size());
    struct Summary {
        float max_sigma_a;
        std::uint8_t emits, nonzero;
    };
    std::vector<Summary> summary(static_cast<std::size_t>(count));
#pragma omp parallel for schedule(dynamic, 64)
    for (long i = 0; i < count; ++i) {
        const float* v = windows + std::size_t(i) * window;
        float smax = 0.0f;
        unsigned emits = 0, nonzero = 0;
        for (int p = 0; p < SparseLattice::stored_voxels; ++p, v += nc) {
            smax = std::max(smax, std::fabs(v[0]));
            nonzero |= v[0] != 0.0f ? 1u : 0u;
            for (int c = 1; c < nc; ++c) emits |= v[c] != 0.0f ? 1u : 0u;
        }
        summary[std::size_t(i)] = {smax, std::uint8_t(emits), std::uint8_t(nonzero | emits)};
    }
    // Storage for the non-empty bricks, in order, then their values copied in parallel.
    std::vector<std::uint32_t> stored(static_cast<std::size_t>(count), SparseLattice::zero_brick);
    for (long i = 0; i < count; ++i) {
        const Summary& s = summary[std::size_t(i)];
        if (!s.nonzero) continue;
        const auto& k = bricks[std::size_t(i)];
        const std::uint32_t b = new_brick();
        stored[std::size_t(i)] = b;
        L_.brick_max_sigma_a[b] = s.max_sigma_a;
        L_.brick_emits[b] = s.emits;
        SparseLattice::Node& node = node_for(k[0], k[1], k[2]);
        constexpr int m = SparseLattice::node_bricks - 1;
        node.bricks[std::size_t((((k[2] & m) << SparseLattice::log2_node) | (k[1] & m)) << SparseLattice::log2_node |
                                (k[0] & m))] = b;
        node.max_sigma_a = std::max(node.max_sigma_a, s.max_sigma_a);
        node.emits = node.emits || s.emits;
    }
#pragma omp parallel for schedule(dynamic, 64)
    for (long i = 0; i < count; ++i) {
        const std::uint32_t b = stored[std::size_t(i)];
        if (b == SparseLattice::zero_brick) continue;
        std::memcpy(L_.brick_ptr[b], windows + std::size_t(i) * window, sizeof(float) * window);
    }
}

SparseLattice SparseLatticeBuilder::finish() {
    const int shift = SparseLattice::log2_brick + SparseLattice::log2_node;
    const int n[3] = {L_.nx, L_.ny, L_.nz};
    double places = 1.0;
    for (int a = 0; a < 3; ++a) {
        L_.node_dims[a] = ((n[a] - 1 + L_.align[a]) >> shift) + 1;
        places *= L_.node_dims[a];
    }
    if (places <= double(SparseLattice::max_node_table)) {
        L_.node_table.assign(static_cast<std::size_t>(places), SparseLattice::no_node);
        for (std::size_t i = 0; i < L_.nodes.size(); ++i) {
            const auto& c = L_.nodes[i].coords;
            L_.node_table[(std::size_t(c[2]) * std::size_t(L_.node_dims[1]) + std::size_t(c[1])) *
                              std::size_t(L_.node_dims[0]) +
                          std::size_t(c[0])] = std::uint32_t(i);
        }
    }
    return std::move(L_);
}

}  // namespace pyre::detail
