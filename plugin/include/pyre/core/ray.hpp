#pragma once
// Rays and axis-aligned boxes in world space (metres), with the slab intersection
// used for the medium's start and end points (Nilsson & Kinner 2013, §4).
#include "pyre/core/vec3.hpp"

namespace pyre {

// r(t) = origin + t · direction; t is in metres when direction is unit length.
struct Ray {
    Vec3 origin;
    Vec3 direction;
    Vec3 at(double t) const { return origin + direction * t; }
};

// An axis-aligned box [lo, hi] (closed).
struct Box {
    Vec3 lo;
    Vec3 hi;
    Vec3 centre() const { return (lo + hi) * 0.5; }
    Vec3 extent() const { return hi - lo; }
    bool contains(const Vec3& p) const {
        return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z &&
               p.z <= hi.z;
    }
    bool empty() const { return !(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z); }
};

// The six faces of a box, as walls: index = 2·axis + (0 for the low side, 1 for the high).
enum class BoxFace : int { XLow = 0, XHigh = 1, YLow = 2, YHigh = 3, ZLow = 4, ZHigh = 5 };
inline constexpr int face_axis(BoxFace f) { return static_cast<int>(f) / 2; }
inline constexpr bool face_is_high(BoxFace f) { return (static_cast<int>(f) & 1) != 0; }

// Where a ray crosses a box, clipped to [t_min, t_max]: the chord [t_enter, t_exit]
// and the face it leaves through. `hit` is false when the clipped chord is empty;
// a ray starting inside the box has t_enter = t_min. Grazing rays (in a face's plane)
// count as inside; directions with zero components are handled without NaN.
struct BoxHit {
    bool hit = false;
    double t_enter = 0.0;
    double t_exit = 0.0;
    BoxFace exit_face = BoxFace::XLow;
    bool leaves_box = false;  // the chord ends on exit_face (not cut short by t_max)
};
BoxHit intersect(const Ray& ray, const Box& box, double t_min = 0.0,
                 double t_max = 1.0e300);

}  // namespace pyre
