#pragma once
// A fire file for the room tests: one emitting voxel (a point source of known
// intensity, no absorption) inside a simulation domain recorded in the file metadata,
// or the same voxel in a file without the domain (as other tools write them).
#include "pyre/core/constants.hpp"
#include "pyre/openvdb/grid_io.hpp"
#include "pyre/medium/grid_medium.hpp"
#include "pyre/core/ray.hpp"

#include <array>
#include <cmath>
#include <string>

namespace pyre::test::room {

constexpr double voxel_m = 0.05;
// The domain of the default scene: 1 x 2 x 1 m from the origin.
inline const Box domain_m{Vec3(0.0, 0.0, 0.0), Vec3(1.0, 2.0, 1.0)};
// Emission coefficient of the hot voxel (per metre, r g b) and its intensity e·V.
constexpr std::array<float, 3> emission_per_m{40.0f, 20.0f, 10.0f};
inline double intensity(int channel) {
    return double(emission_per_m[static_cast<std::size_t>(channel)]) * voxel_m * voxel_m * voxel_m;
}

// The file metadata of a simulation domain: its corners, as `pyre simulate` writes them.
inline openvdb::MetaMap domain_metadata(const Box& domain) {
    openvdb::MetaMap meta;
    meta.insertMeta(domain_min_key, openvdb::Vec3DMetadata(openvdb::Vec3d(domain.lo.x, domain.lo.y, domain.lo.z)));
    meta.insertMeta(domain_max_key, openvdb::Vec3DMetadata(openvdb::Vec3d(domain.hi.x, domain.hi.y, domain.hi.z)));
    return meta;
}

// Writes `path` with `emission` (vec3s) and `density` (all zero: σa = 0) active at the
// voxel of index `hot` only, with the file metadata `meta`.
inline void write_point_fire(const std::string& path, const std::array<int, 3>& hot,
                             const openvdb::MetaMap& meta = openvdb::MetaMap()) {
    initialize_vdb();
    auto emission = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    emission->setName("emission");
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    const auto xform = openvdb::math::Transform::createLinearTransform(voxel_m);
    emission->setTransform(xform);
    density->setTransform(xform->copy());
    const openvdb::Coord c(hot[0], hot[1], hot[2]);
    emission->tree().setValue(c, openvdb::Vec3s(emission_per_m[0], emission_per_m[1], emission_per_m[2]));
    density->tree().setValueOn(c, 0.0f);
    write_vdb_atomic(path, {emission, density}, meta);
}

// The hot voxel's centre (OpenVDB: index × voxel size).
inline Vec3 source_m(const std::array<int, 3>& hot) {
    return Vec3(hot[0] * voxel_m, hot[1] * voxel_m, hot[2] * voxel_m);
}

// Lambertian radiance albedo·I·cosθ/(π r²) of a wall point p (inward normal n) lit by a
// point source of intensity I at s: the reference the walls are checked against.
inline double wall_radiance(double albedo, double I, const Vec3& s, const Vec3& p, const Vec3& n) {
    const Vec3 d = s - p;
    const double r = length(d);
    const double cos_theta = dot(d, n) / r;
    return cos_theta > 0.0 ? albedo * I * cos_theta / (constants::pi * r * r) : 0.0;
}

// The inward normal of a box face.
inline Vec3 inward_normal(BoxFace face) {
    Vec3 n(0.0, 0.0, 0.0);
    n[face_axis(face)] = face_is_high(face) ? -1.0 : 1.0;
    return n;
}

}  // namespace pyre::test::room
