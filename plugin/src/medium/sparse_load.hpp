#pragma once
// The sparse layout's load (docs/render.md, "Layouts"): which bricks a file's grids can
// reach, the memory they need, and the bricks filled through the same channel fills as
// the dense lattice.
#include "medium/channel_fill.hpp"
#include "medium/sparse_lattice.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace pyre::detail {

struct SparseMedium {
    std::shared_ptr<const SparseLattice> lattice;
    std::uint64_t load_peak_bytes = 0;
};

// The sparse bricks of `grids` over `extent` (the box `box`, its geometry set), when
// options.layout is Sparse, or Auto and the dense lattice would need more than twice
// the bricks' bound; nullopt where the dense lattice is to be used. Checks the memory
// first: Error(InputFile) naming `lattice` when it does not fit.
std::optional<SparseMedium> load_sparse(const MediumSource& source, const GridChoice& grids,
                                        const LatticeExtent& extent, const DenseLattice& box,
                                        const ChannelRecipe& recipe, const MediumOptions& options,
                                        const std::string& lattice);

}  // namespace pyre::detail
