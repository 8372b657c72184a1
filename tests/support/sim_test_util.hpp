#pragma once
// Helpers for the simulator's tests: reading values back from FireSolver's grids.
#include "sim/fire_solver.hpp"
#include "simulate_io/frame_grids.hpp"

#include <openvdb/openvdb.h>

#include <optional>
#include <string>

namespace pyre::sim::test {

inline openvdb::GridBase::Ptr find_grid(const openvdb::GridPtrVec& grids, const std::string& name) {
    for (const auto& g : grids)
        if (g->getName() == name) return g;
    return nullptr;
}

inline openvdb::FloatGrid::Ptr float_grid(const openvdb::GridPtrVec& grids, const std::string& name) {
    return openvdb::gridPtrCast<openvdb::FloatGrid>(find_grid(grids, name));
}

inline openvdb::Vec3SGrid::Ptr vec_grid(const openvdb::GridPtrVec& grids, const std::string& name) {
    return openvdb::gridPtrCast<openvdb::Vec3SGrid>(find_grid(grids, name));
}

// Height (metres from the domain origin) of the lowest crossing from fuel (negative)
// to outside (positive) of the `fuel` level set going up the column (i, k), linearly
// interpolated between cell centres.
inline std::optional<double> front_height_m(const FireSolver& solver, int i, int k, int from_j = 0) {
    const auto grids = frame_grids(solver.output());
    const auto fuel = float_grid(grids, "fuel");
    const auto acc = fuel->getConstAccessor();
    const double h = solver.scene().cell_size_m;
    for (int j = from_j; j + 1 < solver.scene().cells[1]; ++j) {
        const float a = acc.getValue(openvdb::Coord(i, j, k)), b = acc.getValue(openvdb::Coord(i, j + 1, k));
        if (a < 0.0f && b >= 0.0f) {
            const double t = double(a) / double(a - b);
            return (j + 0.5 + t) * h;
        }
    }
    return std::nullopt;
}

// Cell-centred velocity of cell (i, j, k) from the `vel` grid.
inline openvdb::Vec3s velocity(const FireSolver& solver, int i, int j, int k) {
    const auto vel = vec_grid(frame_grids(solver.output()), "vel");
    return vel->getConstAccessor().getValue(openvdb::Coord(i, j, k));
}

}  // namespace pyre::sim::test
