#pragma once
// The sparse layout of a medium's lattice: the same voxels as DenseLattice (channel c of
// voxel (x, y, z) of an nx × ny × nz box, centred at world_origin + (x, y, z)·h), but
// stored only where a trilinear sample can be non-zero, in bricks of 8³ voxels, and a
// brick's values read as exactly zero everywhere else.
//
// Bricks lie on the multiples of 8 of the grids' own index space (an OpenVDB leaf is one
// brick): lattice voxel x is voxel (x + align) & 7 of brick (x + align) >> 3. A brick
// holds 9³ voxels, its own 8³ and the first layer of its +x, +y and +z neighbours, so
// that every trilinear sample whose lower corner lies in the brick reads one brick
// (the eight corners at fixed offsets, as in the dense lattice). Voxels outside the box
// are held as 0 there; the sample clamps to the box as the dense one does, so they are
// read only with weight 0.
//
// Two levels above the voxels, for lookups and empty-space skipping: bricks (8³
// voxels) and nodes of 16³ bricks (128³ voxels), each with the maximum |σa| over the
// voxels its samples read and whether any emission channel is non-zero there. Nodes are
// found through a hash table, so memory follows the stored bricks, not the box.
#include "pyre/core/ray.hpp"
#include "pyre/medium/grid_medium.hpp"
#include "io/vdb_decoder.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

namespace pyre::detail {

struct SparseLattice {
    SparseLattice() = default;
    SparseLattice(SparseLattice&&) = default;  // brick_ptr stays valid: the slabs' buffers move
    SparseLattice& operator=(SparseLattice&&) = default;
    SparseLattice(const SparseLattice&) = delete;  // would point into the other's slabs
    SparseLattice& operator=(const SparseLattice&) = delete;
    static constexpr int log2_brick = 3;
    static constexpr int brick_voxels = 1 << log2_brick;      // 8 voxels a side
    static constexpr int stored_side = brick_voxels + 1;       // 9: the +1 layer
    static constexpr int stored_voxels = stored_side * stored_side * stored_side;  // 729
    static constexpr int log2_node = 4;                        // 16 bricks a side
    static constexpr int node_bricks = 1 << log2_node;
    static constexpr int node_slots = node_bricks * node_bricks * node_bricks;  // 4096
    // Bricks are allocated a slab at a time, each slab as large as the bricks stored
    // before it (so at most about half the last slab is unused), from 64 bricks up to
    // 32 MiB; slabs of 8 MiB or more are faulted in at once, on all cores.
    static constexpr std::size_t first_slab_bricks = 64;
    static constexpr std::size_t max_slab_bytes = std::size_t(32) << 20;
    static constexpr std::uint32_t zero_brick = 0;  // brick 0 holds zeros: every absent brick

    int nx = 0, ny = 0, nz = 0;
    int channel_count = 0;
    double voxel_size_m = 0.0;
    Vec3 world_origin;  // centre of voxel (0, 0, 0)
    std::array<int, 3> align{0, 0, 0};  // lattice voxel x lies at brick coordinate x + align

    struct Node {
        std::array<int, 3> coords{0, 0, 0};            // node coordinates (brick coordinates >> log2_node)
        std::array<std::uint32_t, node_slots> bricks;  // [z][y][x] in the node; zero_brick if none
        float max_sigma_a = 0.0f;
        bool emits = false;
    };
    std::vector<Node> nodes;
    std::unordered_map<std::uint64_t, std::uint32_t> node_of;  // key(node coordinates) → index
    std::vector<LatticeData> slabs;  // the bricks' storage (brick_ptr points into it)
    std::vector<float> brick_max_sigma_a;  // per brick: max |σa| over its 9³ voxels
    std::vector<std::uint8_t> brick_emits;  // per brick: any emission channel non-zero there
    std::size_t brick_count = 0;            // stored bricks, the zero brick included
    std::vector<float*> brick_ptr;          // brick b's 9³ voxels

    std::size_t brick_floats() const { return std::size_t(stored_voxels) * std::size_t(channel_count); }
    const float* brick_data(std::uint32_t b) const { return brick_ptr[b]; }
    // Node coordinates (brick coordinates >> log2_node, each < 2²¹) packed into one key.
    static std::uint64_t node_key(int nx_, int ny_, int nz_) {
        return std::uint64_t(nx_) | (std::uint64_t(ny_) << 21) | (std::uint64_t(nz_) << 42);
    }
    // Where the box's node grid has at most 2²² places (boxes up to 2048 × 2048 × 2048
    // voxels, and many more elongated ones): node_table[(z·dy + y)·dx + x] is the node
    // at (x, y, z) or no_node, so that a look-up is two loads, not a hash; else empty.
    static constexpr std::uint32_t no_node = 0xFFFFFFFFu;
    static constexpr std::size_t max_node_table = std::size_t(1) << 22;
    std::vector<std::uint32_t> node_table;
    std::array<int, 3> node_dims{0, 0, 0};
    // The node at node coordinates (x, y, z), or no_node.
    std::uint32_t node_at(int x, int y, int z) const {
        if (!node_table.empty()) {
            if (x >= node_dims[0] || y >= node_dims[1] || z >= node_dims[2]) return no_node;
            return node_table[(std::size_t(z) * std::size_t(node_dims[1]) + std::size_t(y)) * std::size_t(node_dims[0]) +
                              std::size_t(x)];
        }
        const auto it = node_of.find(node_key(x, y, z));
        return it == node_of.end() ? no_node : it->second;
    }
    // The brick at brick coordinates (bx, by, bz) (each >= 0), or zero_brick.
    std::uint32_t brick_at(int bx, int by, int bz) const {
        const std::uint32_t n = node_at(bx >> log2_node, by >> log2_node, bz >> log2_node);
        if (n == no_node) return zero_brick;
        constexpr int m = node_bricks - 1;
        return nodes[n].bricks[std::size_t((((bz & m) << log2_node) | (by & m)) << log2_node | (bx & m))];
    }
    // Voxel (x, y, z) of the box (inside it): channel_count floats, zeros where no
    // brick is stored.
    const float* voxel(int x, int y, int z) const {
        const int gx = x + align[0], gy = y + align[1], gz = z + align[2];
        constexpr int m = brick_voxels - 1;
        return brick_data(brick_at(gx >> log2_brick, gy >> log2_brick, gz >> log2_brick)) +
               std::size_t(((gz & m) * stored_side + (gy & m)) * stored_side + (gx & m)) * std::size_t(channel_count);
    }
    // The memory held: bricks, their maxima, nodes and the table.
    std::uint64_t bytes() const;
};

// Builds a SparseLattice from dense blocks of its box: each block's values are cut into
// bricks, and a brick is stored when any of its 9³ voxels holds a non-zero value.
class SparseLatticeBuilder {
public:
    // The lattice's box and channels (the stored geometry; align from the grids' index
    // origin of voxel 0, that is the box's minimum corner in their index space).
    SparseLatticeBuilder(int nx, int ny, int nz, int channel_count, double voxel_size_m, const Vec3& world_origin,
                         const std::array<int, 3>& index_min);

    // The dense block a builder fills next: the voxels [lo, lo + n) of the box. Blocks
    // are the box cut at the multiples of block_voxels of the brick coordinates, each
    // with one extra layer on its +x, +y and +z sides (inside the box).
    static constexpr int log2_block_bricks = 3;
    static constexpr int block_voxels = SparseLattice::brick_voxels << log2_block_bricks;  // 64: 8 bricks a side
    struct Block {
        std::array<int, 3> lo{0, 0, 0};
        std::array<int, 3> n{0, 0, 0};
    };
    // The blocks that hold every voxel a stored brick can need, from index boxes of the
    // box's voxels (lattice coordinates, inclusive) outside which every channel is zero.
    // Throws std::length_error beyond max_blocks (2²⁴ blocks: 2³³ bricks, beyond any
    // machine's memory).
    static constexpr std::uint64_t max_blocks = std::uint64_t(1) << 24;
    std::vector<Block> blocks_covering(const std::vector<VdbIndexBox>& boxes) const;
    // The bricks (brick coordinates x, y, z; sorted by z, y, x) whose 9³ voxels meet
    // such boxes: every brick that can be stored. Throws std::length_error past
    // max_count (counted with repeats).
    std::vector<std::array<int, 3>> candidate_bricks(const std::vector<VdbIndexBox>& boxes,
                                                     std::uint64_t max_count) const;
    // An upper bound on their number without listing them: the sum over the boxes, at
    // most every brick of the box.
    double candidate_count(const std::vector<VdbIndexBox>& boxes) const;
    // The box voxel of a brick's own first voxel (may lie below 0: the box starts inside
    // the brick).
    std::array<int, 3> brick_first_voxel(const std::array<int, 3>& brick) const;

    // Cuts `block` (the values of its voxels, DenseLattice's layout over block.n) into
    // bricks: those whose lower corner lies in the block (not in its extra layers).
    void add_block(const Block& block, const float* values);
    // Stores each of `bricks` whose window (9³ voxels, z, y, x, channel_count floats
    // each, one after another in `windows`) holds a non-zero value.
    void add_windows(const std::vector<std::array<int, 3>>& bricks, const float* windows);

    SparseLattice finish();

private:
    // The bricks whose 9³ voxels meet `box` (a voxel at brick coordinate g is in brick
    // g >> 3 and in the +1 layer of brick (g − 1) >> 3): r = {x0, y0, z0, x1, y1, z1},
    // inclusive; false when the box misses the lattice.
    bool brick_range(const VdbIndexBox& box, std::array<int, 6>& r) const;
    std::uint32_t new_brick();
    SparseLattice::Node& node_for(int bx, int by, int bz);
    SparseLattice L_;
    float* slab_next_ = nullptr;  // the next brick's place in the last slab
    std::size_t slab_free_ = 0;   // bricks left there
};

// Every voxel of the box that a stored brick holds (its own 8³ part inside the box),
// with its channels; nodes and bricks in the order they were stored.
template <class Visit>
void for_each_stored_voxel(const SparseLattice& L, Visit&& visit) {
    constexpr int B = SparseLattice::brick_voxels, S = SparseLattice::stored_side;
    for (const SparseLattice::Node& node : L.nodes) {
        const int nxk = node.coords[0], nyk = node.coords[1], nzk = node.coords[2];
        for (int s = 0; s < SparseLattice::node_slots; ++s) {
            const std::uint32_t b = node.bricks[std::size_t(s)];
            if (b == SparseLattice::zero_brick) continue;
            const int bx = (nxk << SparseLattice::log2_node) | (s & (SparseLattice::node_bricks - 1));
            const int by = (nyk << SparseLattice::log2_node) | ((s >> SparseLattice::log2_node) & (SparseLattice::node_bricks - 1));
            const int bz = (nzk << SparseLattice::log2_node) | (s >> (2 * SparseLattice::log2_node));
            const float* data = L.brick_data(b);
            for (int z = 0; z < B; ++z)
                for (int y = 0; y < B; ++y)
                    for (int x = 0; x < B; ++x) {
                        const int vx = bx * B + x - L.align[0], vy = by * B + y - L.align[1],
                                  vz = bz * B + z - L.align[2];
                        if (vx < 0 || vy < 0 || vz < 0 || vx >= L.nx || vy >= L.ny || vz >= L.nz) continue;
                        visit(vx, vy, vz, data + std::size_t((z * S + y) * S + x) * std::size_t(L.channel_count));
                    }
        }
    }
}

}  // namespace pyre::detail
