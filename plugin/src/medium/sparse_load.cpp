#include "medium/sparse_load.hpp"

#include "pyre/core/error.hpp"
#include "pyre/core/memory_limit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace pyre::detail {

namespace {

// The sparse layout's load. Every brick the grids' nodes can reach is a candidate;
// where every grid lies on the reference lattice the candidates' windows (9³ voxels
// each) are filled straight from the decoded leaves, a batch at a time, by the same
// channel fills as the dense lattice; else the box's 64³ blocks that hold candidates
// are filled densely and cut. Either way a brick is kept when a voxel is non-zero.
class SparseLoad {
public:
    SparseLoad(const detail::MediumSource& source, const GridChoice& grids, const LatticeExtent& extent,
               const DenseLattice& box)
        : source_(source), grids_(grids), extent_(extent), box_(box),
          builder_(box.nx, box.ny, box.nz, box.channel_count, box.voxel_size_m, box.world_origin,
                   extent.frame.box.min) {
        // Emission from temperature is zero wherever σa is: the temperature's nodes do not
        // place bricks.
        for (const std::string& grid : grids.read()) {
            windows_ = windows_ && source.fills_windows(grid, extent.frame);
            if (grid == grids.temperature) continue;
            for (detail::VdbIndexBox b : source.node_boxes(grid, extent.frame)) {
                for (int a = 0; a < 3; ++a) {
                    b.min[a] = int(std::max<std::int64_t>(std::int64_t(b.min[a]) - extent.frame.box.min[a], 0));
                    b.max[a] = int(std::min<std::int64_t>(std::int64_t(b.max[a]) - extent.frame.box.min[a],
                                                          extent.n[a] - 1));
                }
                boxes_.push_back(b);
            }
        }
        try {
            // 2²⁶ bricks (780 GB in rgb): beyond any machine, refused by the memory check.
            bricks_ = builder_.candidate_bricks(boxes_, std::uint64_t(1) << 26);
            if (!windows_) blocks_ = builder_.blocks_covering(boxes_);
        } catch (const std::length_error&) {
            too_large_ = true;  // refused by check_memory, with the bound below
        }
    }

    // The most the bricks can take (every candidate stored, and the zero brick).
    double brick_bytes_bound() const {
        const double bricks = too_large_ ? builder_.candidate_count(boxes_) : double(bricks_.size());
        return (bricks + 1.0) * detail::SparseLattice::stored_voxels * box_.channel_count * sizeof(float);
    }

    // The load's peak: the bricks' bound, one batch (or block) of channels and
    // temporaries (the chemiluminescence's RGB, a temperature grid), the largest decoded
    // block of a resampled grid, the candidates and the nodes. Throws InputFile naming
    // `lattice` when it exceeds the limit.
    std::uint64_t check_memory(const MediumOptions& options, const std::string& lattice) const {
        const double floats_per_voxel =
            box_.channel_count + (grids_.core.empty() ? 0 : 3) + (grids_.temperature.empty() ? 0 : 1);
        const double batch_voxels = windows_ ? double(batch_bricks()) * detail::SparseLattice::stored_voxels
                                             : std::pow(double(detail::SparseLatticeBuilder::block_voxels + 1), 3);
        const double nodes = double(bricks_.size()) / detail::SparseLattice::node_slots * 8.0 *
                                 sizeof(detail::SparseLattice::Node) + sizeof(detail::SparseLattice::Node);
        std::uint64_t scratch_bytes = 0;
        if (!blocks_.empty())
            for (const auto& grid : grids_.read())
                scratch_bytes = std::max(scratch_bytes, source_.fill_scratch_bytes(grid, block_frame(blocks_.front())));
        const double bytes = brick_bytes_bound() + nodes + batch_voxels * floats_per_voxel * sizeof(float) +
                             double(bricks_.size()) * 2 * sizeof(bricks_[0]) + double(scratch_bytes);
        if (bytes > 1.0e18) throw Error(ErrorKind::InputFile, lattice + " is too large to hold in memory");
        const auto peak = static_cast<std::uint64_t>(bytes);
        const MemoryLimit limit = options.memory_limit ? *options.memory_limit : MemoryLimit::of_this_process();
        const std::string what = lattice + " in sparse bricks";
        require_memory(options.held_bytes == 0
                           ? what
                           : what + " (with the " + format_bytes(options.held_bytes) + " the caller holds)",
                       peak + options.held_bytes, limit, ErrorKind::InputFile);
        return peak;
    }

    std::shared_ptr<const detail::SparseLattice> build(const ChannelRecipe& recipe) {
        if (too_large_)
            throw Error(ErrorKind::InputFile, source_.path() + ": the medium would need more than 2^26 sparse bricks (" +
                                                  format_bytes(std::uint64_t(brick_bytes_bound())) + ")");
        if (windows_)
            build_from_windows(recipe);
        else
            build_from_blocks(recipe);
        return std::make_shared<const detail::SparseLattice>(builder_.finish());
    }

private:
    // Candidates per batch: about 32 MiB of channels.
    std::size_t batch_bricks() const {
        const std::size_t per = std::size_t(detail::SparseLattice::stored_voxels) * std::size_t(box_.channel_count) *
                                sizeof(float);
        return std::max<std::size_t>(1, std::min(bricks_.size(), std::max<std::size_t>(64, (std::size_t(32) << 20) / per)));
    }

    void build_from_windows(const ChannelRecipe& recipe) {
        constexpr int S = detail::SparseLattice::stored_side;
        DenseLattice batch;
        batch.channel_count = box_.channel_count;
        batch.voxel_size_m = box_.voxel_size_m;
        batch.ny = batch.nz = 1;
        std::vector<std::array<int, 3>> bricks, origins, first_voxels;
        const double h = box_.voxel_size_m;
        for (std::size_t start = 0; start < bricks_.size(); start += batch_bricks()) {
            const std::size_t end = std::min(bricks_.size(), start + batch_bricks());
            bricks.assign(bricks_.begin() + long(start), bricks_.begin() + long(end));
            origins.clear();
            first_voxels.clear();
            for (const auto& b : bricks) {
                const std::array<int, 3> v = builder_.brick_first_voxel(b);
                first_voxels.push_back(v);
                origins.push_back({extent_.frame.box.min[0] + v[0], extent_.frame.box.min[1] + v[1],
                                   extent_.frame.box.min[2] + v[2]});
            }
            batch.nx = int(bricks.size()) * detail::SparseLattice::stored_voxels;
            zero(batch, std::size_t(batch.nx) * std::size_t(batch.channel_count));
            FillTarget target{
                [&](const std::string& grid, float* dst, std::size_t stride, std::size_t offset, float scale) {
                    source_.fill_windows(grid, extent_.frame, origins, dst, stride, offset, scale);
                },
                [&](long v) {
                    const auto& f = first_voxels[std::size_t(v / detail::SparseLattice::stored_voxels)];
                    const long p = v % detail::SparseLattice::stored_voxels;
                    return box_.world_origin + Vec3(f[0] + p % S, f[1] + (p / S) % S, f[2] + p / (S * S)) * h;
                },
                [&](long v) {  // a brick's own 8³, not its +1 layer
                    const long p = v % detail::SparseLattice::stored_voxels;
                    return p % S < S - 1 && (p / S) % S < S - 1 && p / (S * S) < S - 1;
                },
                long(box_.nx) * long(box_.ny) * long(box_.nz)};
            fill_channels(source_, std::move(target), grids_, recipe, batch);
            builder_.add_windows(bricks, batch.data.data());
        }
    }

    void build_from_blocks(const ChannelRecipe& recipe) {
        DenseLattice block;
        block.channel_count = box_.channel_count;
        block.voxel_size_m = box_.voxel_size_m;
        for (const auto& b : blocks_) {
            block.nx = b.n[0];
            block.ny = b.n[1];
            block.nz = b.n[2];
            block.world_origin = box_.world_origin + Vec3(b.lo[0], b.lo[1], b.lo[2]) * box_.voxel_size_m;
            zero(block, std::size_t(b.n[0]) * std::size_t(b.n[1]) * std::size_t(b.n[2]) *
                            std::size_t(box_.channel_count));
            const detail::LatticePlacement frame = block_frame(b);
            FillTarget target = box_target(source_, frame, block);
            // The block's own voxels: not its +1 layer where that is the next block's.
            int own[3];
            for (int a = 0; a < 3; ++a) {
                const int B = detail::SparseLatticeBuilder::block_voxels;
                const int g = b.lo[a] + builder_align(a);
                own[a] = std::min(b.n[a], (g / B + 1) * B - g);
            }
            target.counted = [own, &block](long v) {
                return v % block.nx < own[0] && (v / block.nx) % block.ny < own[1] && v / (long(block.nx) * block.ny) < own[2];
            };
            target.box_voxels = long(box_.nx) * long(box_.ny) * long(box_.nz);
            fill_channels(source_, std::move(target), grids_, recipe, block);
            builder_.add_block(b, block.data.data());
        }
    }

    // The lattice's voxel x lies at brick coordinate x + align.
    int builder_align(int a) const {
        const int m = extent_.frame.box.min[a];
        return m - (m >= 0 ? m / 8 : -((-m + 7) / 8)) * 8;
    }

    // L's data as n zeros (reused from batch to batch), zeroed on all cores.
    static void zero(DenseLattice& L, std::size_t n) {
        if (L.data.size() != n) L.data.resize(n);  // uninitialised
        float* p = L.data.data();
        constexpr long chunk = 1L << 16;
        const long chunks = (long(n) + chunk - 1) / chunk;
#pragma omp parallel for schedule(static)
        for (long c = 0; c < chunks; ++c)
            std::memset(p + c * chunk, 0, std::size_t(std::min(long(n), (c + 1) * chunk) - c * chunk) * sizeof(float));
    }

    // The block's voxels as a placement in the reference grid's index space.
    detail::LatticePlacement block_frame(const detail::SparseLatticeBuilder::Block& b) const {
        detail::LatticePlacement f = extent_.frame;
        for (int a = 0; a < 3; ++a) {
            f.box.min[a] = extent_.frame.box.min[a] + b.lo[a];
            f.box.max[a] = f.box.min[a] + b.n[a] - 1;
        }
        f.world_origin = extent_.frame.world_origin + Vec3(b.lo[0], b.lo[1], b.lo[2]) * extent_.frame.voxel_size_m;
        return f;
    }

    const detail::MediumSource& source_;
    const GridChoice& grids_;
    const LatticeExtent& extent_;
    const DenseLattice& box_;
    detail::SparseLatticeBuilder builder_;
    std::vector<detail::VdbIndexBox> boxes_;
    std::vector<std::array<int, 3>> bricks_;  // the candidates
    std::vector<detail::SparseLatticeBuilder::Block> blocks_;
    bool windows_ = true;
    bool too_large_ = false;
};

// Whether the sparse layout can hold a box of n voxels a side (node keys: 2²⁸).
bool sparse_can_hold(const LatticeExtent& extent) {
    for (int a = 0; a < 3; ++a)
        if (extent.n[a] > (std::int64_t(1) << 28) - 2 * detail::SparseLattice::brick_voxels) return false;
    return true;
}

}  // namespace

std::optional<SparseMedium> load_sparse(const MediumSource& source, const GridChoice& grids,
                                        const LatticeExtent& extent, const DenseLattice& box,
                                        const ChannelRecipe& recipe, const MediumOptions& options,
                                        const std::string& lattice) {
    if (options.layout == MediumLayout::Dense || !sparse_can_hold(extent)) return std::nullopt;
    SparseLoad sparse(source, grids, extent, box);
    const double dense_bytes = extent.voxels() * box.channel_count * sizeof(float);
    if (options.layout != MediumLayout::Sparse && !(dense_bytes > 2.0 * sparse.brick_bytes_bound())) return std::nullopt;
    SparseMedium m;
    m.load_peak_bytes = sparse.check_memory(options, lattice);
    m.lattice = sparse.build(recipe);
    return m;
}

}  // namespace pyre::detail
