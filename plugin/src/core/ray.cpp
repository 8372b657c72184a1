#include "pyre/core/ray.hpp"

#include <limits>

namespace pyre {

BoxHit intersect(const Ray& ray, const Box& box, double t_min, double t_max) {
    BoxHit result;
    double t_near = -std::numeric_limits<double>::infinity();
    double t_far = std::numeric_limits<double>::infinity();
    int far_face = 0;
    for (int axis = 0; axis < 3; ++axis) {
        const double o = ray.origin[axis];
        const double d = ray.direction[axis];
        const double lo = box.lo[axis];
        const double hi = box.hi[axis];
        if (d == 0.0) {
            // Parallel to this slab: inside it (faces included) or a miss.
            if (o < lo || o > hi) return result;
            continue;
        }
        const double inv = 1.0 / d;
        double ta = (lo - o) * inv;
        double tb = (hi - o) * inv;
        int exit_face = 2 * axis + 1;  // leaving through the high side when d > 0
        if (ta > tb) {
            const double tmp = ta;
            ta = tb;
            tb = tmp;
            exit_face = 2 * axis;
        }
        if (ta > t_near) t_near = ta;
        if (tb < t_far) {
            t_far = tb;
            far_face = exit_face;
        }
    }
    const double enter = t_near > t_min ? t_near : t_min;
    const double exit = t_far < t_max ? t_far : t_max;
    if (!(exit > enter)) return result;
    result.hit = true;
    result.t_enter = enter;
    result.t_exit = exit;
    result.exit_face = static_cast<BoxFace>(far_face);
    result.leaves_box = t_far <= t_max;
    return result;
}

}  // namespace pyre
