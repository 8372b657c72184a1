#include "sim/mac_grid.hpp"

#include <omp.h>

namespace pyre::sim {

MacGrid::MacGrid(Dims cells, float dx_m) : cells_(cells), dx_m_(dx_m) {
    for (int axis = 0; axis < 3; ++axis) {
        Vec3f offset{0.5f, 0.5f, 0.5f};
        offset[axis] = 0.0f;
        uvw_[axis] = Field3(face_dims(cells, axis), dx_m, offset);
    }
}

float MacGrid::max_abs() const {
    float result = 0.0f;
    for (const Field3& f : uvw_) {
        const std::vector<float>& d = f.data();
        float m = 0.0f;
        // max is order independent: the result is bitwise repeatable.
#pragma omp parallel for schedule(static) if (parallel_worth(d.size())) reduction(max : m)
        for (std::size_t n = 0; n < d.size(); ++n) m = std::max(m, std::fabs(d[n]));
        result = std::max(result, m);
    }
    return result;
}

}  // namespace pyre::sim
