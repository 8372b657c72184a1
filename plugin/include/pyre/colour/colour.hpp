#pragma once
// Colour values that carry their space: CIE XYZ (D65-referred, the config's
// CIE-XYZ-D65 space), chromaticity, RGB in a named OCIO colour space, and the linear
// maps between them, named destination_from_source.
#include <array>
#include <string>

namespace pyre {

// CIE 1931 tristimulus values. Radiometric by default: ∫ L_λ x̄ dλ etc. with L_λ in
// W·m⁻³·sr⁻¹ (so X, Y, Z in W·m⁻²·sr⁻¹); photometric luminance is K_m·Y.
struct XYZ {
    double X = 0.0, Y = 0.0, Z = 0.0;

    XYZ& operator+=(const XYZ& o) { X += o.X; Y += o.Y; Z += o.Z; return *this; }
    friend XYZ operator+(XYZ a, const XYZ& b) { return a += b; }
    friend XYZ operator*(double s, const XYZ& c) { return {s * c.X, s * c.Y, s * c.Z}; }
    friend XYZ operator*(const XYZ& c, double s) { return s * c; }
};

// CIE 1931 xy chromaticity.
struct Chromaticity {
    double x = 0.0, y = 0.0;
};

// xy of `c`; (0, 0) for black.
Chromaticity chromaticity(const XYZ& c);
// The XYZ of chromaticity `xy` with luminance `Y`.
XYZ xyz_from_chromaticity(const Chromaticity& xy, double Y = 1.0);
// `c` scaled to Y = 1 (whites "normalised to equal luminance").
XYZ normalised_to_unit_Y(const XYZ& c);

// An RGB triple in the OCIO colour space named `space`.
struct RGB {
    double r = 0.0, g = 0.0, b = 0.0;
    std::string space;
};

// A row-major 3x3 matrix; `apply` computes m·v.
struct Matrix3 {
    std::array<double, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};

    static Matrix3 identity() { return {}; }
    static Matrix3 diagonal(double a, double b, double c) { return {{a, 0, 0, 0, b, 0, 0, 0, c}}; }
    double operator()(int row, int col) const { return m[static_cast<size_t>(row * 3 + col)]; }
    std::array<double, 3> apply(const std::array<double, 3>& v) const;
    Matrix3 inverse() const;  // throws pyre::Error(Numerical) when singular
    friend Matrix3 operator*(const Matrix3& a, const Matrix3& b);
};

// The linear map from CIE XYZ (D65-referred) to RGB in `space`, with any chromatic
// adaptation folded in: what pyre applies per voxel.
struct RGBFromXYZ {
    Matrix3 matrix;
    std::string space;

    RGB operator()(const XYZ& c) const {
        const auto v = matrix.apply({c.X, c.Y, c.Z});
        return {v[0], v[1], v[2], space};
    }
};

// Fixed colorimetric facts (docs/colour.md), used by the built-in fallback and the tests.
namespace colour_facts {
// CIE standard illuminant D65 white point chromaticity.
inline constexpr Chromaticity D65_xy{0.3127, 0.3290};
// CAT02 LMS from XYZ (CIECAM02, CIE 159:2004).
inline const Matrix3 cat02_lms_from_xyz{
    {0.7328, 0.4296, -0.1624, -0.7036, 1.6975, 0.0061, 0.0030, 0.0136, 0.9834}};
// Linear sRGB / Rec.709 from XYZ for D65 = xy(0.3127, 0.3290).
inline const Matrix3 linear_srgb_from_xyz{{3.2409699419, -1.5373831776, -0.4986107603,
                                           -0.9692436363, 1.8759675015, 0.0415550574,
                                           0.0556300797, -0.2039769589, 1.0569715142}};
}  // namespace colour_facts

}  // namespace pyre
