#include "medium/sparse_lattice.hpp"

#include "pyre/core/error.hpp"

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
    b += brick_max_sigma_a.capacity() * sizeof(float) + brick_emits.capacity();
    b += nodes.capacity() * sizeof(Node);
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
    std::fill_n(L_.slabs.back().data(), L_.brick_floats(), 0.0f);
    L_.brick_max_sigma_a[zero] = 0.0f;
    L_.brick_emits[zero] = 0;
}

std::uint32_t SparseLatticeBuilder::new_brick() {
    const std::size_t b = L_.brick_count++;
    if (b % SparseLattice::bricks_per_slab == 0) {
        L_.slabs.emplace_back();
        L_.slabs.back().resize(std::size_t(SparseLattice::bricks_per_slab) * L_.brick_floats());  // uninitialised
    }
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

std::uint64_t SparseLatticeBuilder::brick_bound(const std::vector<VdbIndexBox>& boxes) const {
    const int n[3] = {L_.nx, L_.ny, L_.nz};
    constexpr int shift = SparseLattice::log2_brick;
    // Per box, the bricks whose 9³ voxels meet it; distinct ones counted when they are
    // few enough to list (2²² of them), else the sum (bricks shared by boxes twice).
    std::vector<std::array<int, 6>> ranges;
    double total = 0.0;
    for (const VdbIndexBox& box : boxes) {
        std::array<int, 6> r{};
        bool inside = true;
        for (int a = 0; a < 3; ++a) {
            const int lo = std::max(box.min[a], 0), hi = std::min(box.max[a], n[a] - 1);
            if (lo > hi) inside = false;
            r[a] = std::max(0, (lo + L_.align[a] - 1) >> shift);
            r[3 + a] = (hi + L_.align[a]) >> shift;
        }
        if (!inside) continue;
        total += double(r[3] - r[0] + 1) * double(r[4] - r[1] + 1) * double(r[5] - r[2] + 1);
        ranges.push_back(r);
    }
    if (total > double(1 << 22)) return 1 + static_cast<std::uint64_t>(std::min(total, 1e18));
    std::vector<std::array<int, 3>> bricks;
    bricks.reserve(static_cast<std::size_t>(total));
    for (const auto& r : ranges)
        for (int z = r[2]; z <= r[5]; ++z)
            for (int y = r[1]; y <= r[4]; ++y)
                for (int x = r[0]; x <= r[3]; ++x) bricks.push_back({z, y, x});
    std::sort(bricks.begin(), bricks.end());
    return 1 + std::uint64_t(std::unique(bricks.begin(), bricks.end()) - bricks.begin());
}

void SparseLatticeBuilder::add_block(const Block& block, const float* values) {
    const int nc = L_.channel_count;
    // The bricks whose lower corner lies in the block: brick coordinates of its first
    // voxel's brick, up to 8 a side, within the box.
    int k0[3], count[3];
    for (int a = 0; a < 3; ++a) {
        const int g_lo = block.lo[a] + L_.align[a];
        k0[a] = g_lo >> SparseLattice::log2_brick;
        const int n_axis = a == 0 ? L_.nx : (a == 1 ? L_.ny : L_.nz);
        // Bricks starting at or after the block's first voxel, up to its own last voxel
        // (not its +1 layer), and no further than the box.
        const int own_last = std::min(block.lo[a] + block.n[a] - 1, n_axis - 1) + L_.align[a];
        const int g_end = ((k0[a] + block_voxels / B) << SparseLattice::log2_brick) - 1;
        count[a] = (std::min(own_last, g_end) >> SparseLattice::log2_brick) - k0[a] + 1;
    }
    const long bricks = long(count[0]) * count[1] * count[2];
    const std::size_t sy = std::size_t(nc) * std::size_t(block.n[0]), sz = sy * std::size_t(block.n[1]);
    // Brick k's voxels along axis a, in block-local coordinates: [v0, v0 + 9), of which
    // [i0, i1) lie in the block (the rest are outside the box: zero).
    struct Span {
        int v0, i0, i1;
    };
    const auto span = [&](int a, int k) {
        const int v0 = (k << SparseLattice::log2_brick) - L_.align[a] - block.lo[a];
        return Span{v0, std::max(0, -v0), std::min(S, block.n[a] - v0)};
    };
    const auto brick_of = [&](long i, int& kx, int& ky, int& kz) {
        kx = k0[0] + int(i % count[0]);
        ky = k0[1] + int((i / count[0]) % count[1]);
        kz = k0[2] + int(i / (long(count[0]) * count[1]));
    };
    struct Summary {
        float max_sigma_a;
        std::uint8_t emits, nonzero;
    };
    std::vector<Summary> summary(static_cast<std::size_t>(bricks));
#pragma omp parallel for schedule(dynamic, 8)
    for (long i = 0; i < bricks; ++i) {
        int kx, ky, kz;
        brick_of(i, kx, ky, kz);
        const Span X = span(0, kx), Y = span(1, ky), Z = span(2, kz);
        float smax = 0.0f;
        unsigned emits = 0, nonzero = 0;
        for (int z = Z.i0; z < Z.i1; ++z)
            for (int y = Y.i0; y < Y.i1; ++y) {
                const float* row = values + std::size_t(Z.v0 + z) * sz + std::size_t(Y.v0 + y) * sy;
                for (int x = X.i0; x < X.i1; ++x) {
                    const float* v = row + std::size_t(X.v0 + x) * std::size_t(nc);
                    smax = std::max(smax, std::fabs(v[0]));
                    nonzero |= v[0] != 0.0f ? 1u : 0u;
                    for (int c = 1; c < nc; ++c) emits |= v[c] != 0.0f ? 1u : 0u;
                }
            }
        summary[std::size_t(i)] = {smax, std::uint8_t(emits), std::uint8_t(nonzero | emits)};
    }
    // Storage for the non-empty bricks, in order, then their values copied in parallel.
    std::vector<std::uint32_t> stored(static_cast<std::size_t>(bricks), SparseLattice::zero_brick);
    for (long i = 0; i < bricks; ++i) {
        const Summary& s = summary[std::size_t(i)];
        if (!s.nonzero) continue;
        int kx, ky, kz;
        brick_of(i, kx, ky, kz);
        const std::uint32_t b = new_brick();
        stored[std::size_t(i)] = b;
        L_.brick_max_sigma_a[b] = s.max_sigma_a;
        L_.brick_emits[b] = s.emits;
        SparseLattice::Node& node = node_for(kx, ky, kz);
        constexpr int m = SparseLattice::node_bricks - 1;
        node.bricks[std::size_t((((kz & m) << SparseLattice::log2_node) | (ky & m)) << SparseLattice::log2_node |
                                (kx & m))] = b;
        node.max_sigma_a = std::max(node.max_sigma_a, s.max_sigma_a);
        node.emits = node.emits || s.emits;
    }
#pragma omp parallel for schedule(dynamic, 8)
    for (long i = 0; i < bricks; ++i) {
        const std::uint32_t b = stored[std::size_t(i)];
        if (b == SparseLattice::zero_brick) continue;
        int kx, ky, kz;
        brick_of(i, kx, ky, kz);
        const Span X = span(0, kx), Y = span(1, ky), Z = span(2, kz);
        float* out = const_cast<float*>(L_.brick_data(b));
        const std::size_t row_floats = std::size_t(S) * std::size_t(nc);
        for (int z = 0; z < S; ++z)
            for (int y = 0; y < S; ++y, out += row_floats) {
                if (z < Z.i0 || z >= Z.i1 || y < Y.i0 || y >= Y.i1 || X.i0 >= X.i1) {
                    std::fill_n(out, row_floats, 0.0f);
                    continue;
                }
                const float* row = values + std::size_t(Z.v0 + z) * sz + std::size_t(Y.v0 + y) * sy +
                                   std::size_t(X.v0 + X.i0) * std::size_t(nc);
                std::fill_n(out, std::size_t(X.i0) * std::size_t(nc), 0.0f);
                std::memcpy(out + std::size_t(X.i0) * std::size_t(nc), row,
                            sizeof(float) * std::size_t(X.i1 - X.i0) * std::size_t(nc));
                std::fill(out + std::size_t(X.i1) * std::size_t(nc), out + row_floats, 0.0f);
            }
    }
}

SparseLattice SparseLatticeBuilder::finish() { return std::move(L_); }

}  // namespace pyre::detail
