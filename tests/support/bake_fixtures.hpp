#pragma once
// Small volumes for the bake tests, built in memory.
#include "pyre/openvdb/grid_io.hpp"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>

#include <functional>

namespace pyre::test {

// A float grid named `name` with every voxel of [0, n)³ active and set by f(i, j, k).
inline openvdb::FloatGrid::Ptr make_block(const std::string& name, int n, double voxel_size_m,
                                          const std::function<float(int, int, int)>& f) {
    initialize_vdb();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName(name);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel_size_m));
    auto acc = grid->getAccessor();
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) acc.setValueOn(openvdb::Coord(i, j, k), f(i, j, k));
    return grid;
}

inline openvdb::FloatGrid::Ptr make_uniform(const std::string& name, int n, double voxel_size_m,
                                            float value) {
    return make_block(name, n, voxel_size_m, [value](int, int, int) { return value; });
}

}  // namespace pyre::test
