#include "pyre/colour/colour.hpp"

#include "pyre/core/error.hpp"

#include <cmath>

namespace pyre {

Chromaticity chromaticity(const XYZ& c) {
    const double sum = c.X + c.Y + c.Z;
    if (sum == 0.0) return {0.0, 0.0};
    return {c.X / sum, c.Y / sum};
}

XYZ xyz_from_chromaticity(const Chromaticity& xy, double Y) {
    if (xy.y == 0.0) return {0.0, 0.0, 0.0};
    return {xy.x * Y / xy.y, Y, (1.0 - xy.x - xy.y) * Y / xy.y};
}

XYZ normalised_to_unit_Y(const XYZ& c) {
    if (c.Y == 0.0) throw Error(ErrorKind::Numerical, "cannot normalise a white with Y = 0");
    return (1.0 / c.Y) * c;
}

std::array<double, 3> Matrix3::apply(const std::array<double, 3>& v) const {
    return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
            m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}

Matrix3 operator*(const Matrix3& a, const Matrix3& b) {
    Matrix3 r;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double s = 0.0;
            for (int k = 0; k < 3; ++k) s += a(i, k) * b(k, j);
            r.m[static_cast<size_t>(i * 3 + j)] = s;
        }
    return r;
}

Matrix3 Matrix3::inverse() const {
    const auto& a = m;
    const double c00 = a[4] * a[8] - a[5] * a[7], c01 = a[5] * a[6] - a[3] * a[8],
                 c02 = a[3] * a[7] - a[4] * a[6];
    const double det = a[0] * c00 + a[1] * c01 + a[2] * c02;
    if (!(std::abs(det) > 1e-300)) throw Error(ErrorKind::Numerical, "singular 3x3 matrix");
    const double s = 1.0 / det;
    Matrix3 r;
    r.m = {c00 * s, (a[2] * a[7] - a[1] * a[8]) * s, (a[1] * a[5] - a[2] * a[4]) * s,
           c01 * s, (a[0] * a[8] - a[2] * a[6]) * s, (a[2] * a[3] - a[0] * a[5]) * s,
           c02 * s, (a[1] * a[6] - a[0] * a[7]) * s, (a[0] * a[4] - a[1] * a[3]) * s};
    return r;
}

}  // namespace pyre
