#pragma once
// The channels of a medium's voxels, filled from its grids: the stages GridMedium's two
// layouts share (the dense lattice fills its whole box through them, the sparse one its
// bricks' windows or blocks), so that both hold the same bits.
#include "pyre/medium/grid_medium.hpp"
#include "medium/medium_source.hpp"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace pyre::detail {

// `v` resized to `n` zeros (huge pages, zeroed on all cores).
void allocate_zeroed(LatticeData& v, std::size_t n);

// The grids a medium reads, by role (empty: not read), and the channels they make.
struct GridChoice {
    std::string density, emission, temperature, core;
    std::vector<std::string> band_grids;
    std::vector<std::string> channel_names;
    SpectralBands bands;  // spectral mode

    // Every grid read; the first one's index space is the lattice's.
    std::vector<std::string> read() const {
        std::vector<std::string> names;
        if (!emission.empty()) names.push_back(emission);
        if (!temperature.empty()) names.push_back(temperature);
        names.insert(names.end(), band_grids.begin(), band_grids.end());
        if (!core.empty()) names.push_back(core);
        if (!density.empty()) names.push_back(density);
        return names;
    }
};

// The lattice of `grids`: the union of their active boxes in the first one's space.
// Extents in 64 bits: a legal file may hold voxels near both ends of the int range.
struct LatticeExtent {
    detail::LatticePlacement frame;
    std::int64_t n[3] = {0, 0, 0};
    double voxels() const { return double(n[0]) * double(n[1]) * double(n[2]); }
};
LatticeExtent lattice_extent(const detail::MediumSource& source, const std::vector<std::string>& grids);

// Where a LatticeFill's voxels come from: a grid's values into the voxels
// (MediumSource::fill over a box, or fill_windows over bricks), and each voxel's world
// position (for the messages).
struct FillTarget {
    std::function<void(const std::string& grid, float* dst, std::size_t stride, std::size_t offset, float scale)> fill;
    std::function<Vec3(long voxel)> position;
    std::function<bool(long voxel)> counted;  // the box's own voxels (empty: all)
    long box_voxels = 0;                       // the box's count for messages (0: these)
};

// The target of a dense box of L's shape placed at `frame`.
FillTarget box_target(const detail::MediumSource& source, const detail::LatticePlacement& frame, const DenseLattice& L);

// What turns the grids into channels, besides the grids themselves.
struct ChannelRecipe {
    double sigma_a_per_density = 1.0;
    SpectralBands bands;             // spectral mode
    double spectral_scale = 1.0;     // emission from temperature
    float kelvin_per_unit = 1.0f;    // of the temperature grid
};

// The channels of the target's voxels (a box, a block, or bricks' windows) into `L`
// (zeroed, as many voxels): σa from the density, then the emission (rgb, with the
// chemiluminescence added), the band grids, or the emission from temperature, each
// grid checked as it lands.
void fill_channels(const detail::MediumSource& source, FillTarget target, const GridChoice& grids,
                   const ChannelRecipe& recipe, DenseLattice& L);

}  // namespace pyre::detail
