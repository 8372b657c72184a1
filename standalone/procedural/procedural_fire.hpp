#pragma once
// A built-in procedural fire volume (temperature in K, soot density), for the demo and
// for `pyre bake builtin:fire` until the simulator's output is at hand. Not a
// simulation: a flame-shaped analytic field with deterministic "turbulence".
#include <openvdb/openvdb.h>

#include <string>

namespace pyre {

struct ProceduralFire {
    openvdb::FloatGrid::Ptr temperature;  // K, background 300 K (ambient air)
    openvdb::FloatGrid::Ptr density;      // soot density, 0–1
    double sigma_a_per_density_per_m = 5.0;
    openvdb::MetaMap metadata;            // pyre:sigma_a_per_density, pyre:source, units
};

// The procedural flame in a 1 m × 2 m × 1 m box (y up, origin at the burner's centre
// floor), with `cells_across` voxels across its 1 m width (voxel size 1/cells_across m).
ProceduralFire make_procedural_fire(int cells_across = 64);

// The input name that selects it in `pyre bake`.
inline const std::string procedural_fire_input = "builtin:fire";

}  // namespace pyre
