#pragma once
// The medium's box sides as Lambertian walls lit by the fire's emission (Nilsson &
// Kinner 2013 §4–5). Every emitting voxel is an isotropic point source of intensity
// I = e·V (e the emission coefficient, V the voxel volume); a wall point x with inward
// normal n receives E(x) = Σ I·cosθ/r² and reflects L = albedo·E/π. As in the report
// the light is not attenuated on its way to the wall, unless `attenuate` is set (exact
// method only): each term is then weighted by exp(−∫σa ds) along the segment.
// The walls are the sides of the room (wall_room): the simulation domain when the file
// records one, so that the room stays put from frame to frame, else the medium's box.
#include "pyre/core/enum_names.hpp"
#include "pyre/medium/grid_medium.hpp"

#include <array>
#include <memory>
#include <string>

namespace pyre {

enum class WallMethod {
    None,
    Exact,      // the report's naive sum over every emitting voxel
    MeanPoint,  // the report's speed-up: total intensity at its mean position, per channel
    Tree,       // Barnes–Hut sum over an emission octree: nodes that subtend less than
                // `tree_opening` (size / distance) are one point source at their centroid
};

inline constexpr EnumName<WallMethod> kWallMethodNames[] = {
    {WallMethod::None, "none"}, {WallMethod::Exact, "exact"}, {WallMethod::MeanPoint, "mean-point"}, {WallMethod::Tree, "tree"}};

// The box whose sides are the walls, and where it came from.
struct WallRoom {
    Box box;
    // true: the file's simulation domain (GridMedium::domain_box), grown to hold the
    // medium's box should that reach outside it; false: the medium's box (the active
    // voxels widened by ½ voxel), for files that record no domain.
    bool from_domain = false;
};
WallRoom wall_room(const GridMedium& medium);
// "simulation domain (x0, y0, z0)-(x1, y1, z1) m" or "active box (…)-(…) m", for logs.
std::string describe_wall_room(const WallRoom& room);

struct WallSettings {
    WallMethod method = WallMethod::None;
    // Per face (BoxFace order: x−, x+, y− floor, y+ ceiling, z−, z+).
    std::array<bool, 6> enabled{{true, true, true, false, true, true}};
    std::array<float, 6> albedo{{0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f}};
    // Tree only: opening criterion (node size / distance); smaller is more accurate.
    double tree_opening = 0.25;
    // Exact only: attenuate each voxel's light by the medium's transmittance to the wall
    // point, integrated with the midpoint rule at `attenuation_step_m` (0: ½ voxel).
    bool attenuate = false;
    double attenuation_step_m = 0.0;
};

class WallLighting {
public:
    // Gathers the emitting voxels of `medium` (done once; O(voxels)).
    WallLighting(const GridMedium& medium, const WallSettings& settings);
    ~WallLighting();
    WallLighting(const WallLighting&) = delete;
    WallLighting& operator=(const WallLighting&) = delete;

    bool enabled(BoxFace face) const;
    const WallSettings& settings() const { return settings_; }
    // The room whose sides are lit (wall_room of the medium).
    const WallRoom& room() const { return room_; }
    // Irradiance per emission channel at p on `face` (inward normal), W·m⁻² (per unit
    // of the emission channel). E_out gets medium.emission_channel_count() values.
    void irradiance(BoxFace face, const Vec3& p, float* E_out) const;
    // Reflected Lambertian radiance albedo·E/π at p on `face`.
    void radiance(BoxFace face, const Vec3& p, float* L_out) const;
    // Number of emitting voxels (point sources of the exact sum).
    std::size_t emitter_count() const;

    struct Impl;

private:
    const GridMedium& medium_;
    WallSettings settings_;
    WallRoom room_;
    std::unique_ptr<Impl> impl_;
};

}  // namespace pyre
