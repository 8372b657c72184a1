#pragma once
// The perspective pinhole camera of Nilsson & Kinner 2013 Eq. 6, with POV-Ray's
// conventions (docs/render.md): forward f = normalize(look_at − eye),
// right r = normalize(f × up), true up u = r × f (any non-parallel `up` is allowed);
// the field of view is horizontal over the full image width; rays pass through pixel
// centres; row 0 is the top of the image.
#include "pyre/core/ray.hpp"

namespace pyre {

class Camera {
public:
    // Throws pyre::Error(InvalidArgument) naming the parameter when eye == look_at,
    // `up` is parallel to the view direction or zero, hfov is outside (0, 180) degrees,
    // or the image size is not positive.
    Camera(const Vec3& eye, const Vec3& look_at, const Vec3& up, double hfov_deg, int width,
           int height);

    // The unit ray through the centre of pixel (column i, row j), row 0 at the top:
    // direction ∝ f + ((2(i+½)/W − 1)·tan(hfov/2))·r + ((1 − 2(j+½)/H)·tan(hfov/2)·H/W)·u.
    Ray pixel_ray(int i, int j) const;
    // The unit ray at continuous screen coordinates (su, sv) ∈ [−1, 1]², su to the right,
    // sv up; pixel centres are at su = 2(i+½)/W − 1, sv = 1 − 2(j+½)/H.
    Ray screen_ray(double su, double sv) const;

    const Vec3& eye() const { return eye_; }
    const Vec3& look_at() const { return look_at_; }
    const Vec3& up_hint() const { return up_hint_; }
    const Vec3& forward() const { return forward_; }
    const Vec3& right() const { return right_; }
    const Vec3& up() const { return up_; }
    double hfov_deg() const { return hfov_deg_; }
    int width() const { return width_; }
    int height() const { return height_; }

private:
    Vec3 eye_, look_at_, up_hint_;
    Vec3 forward_, right_, up_;
    double hfov_deg_;
    int width_, height_;
    double tan_half_x_, tan_half_y_;
};

// A camera that frames `bounds`: looking at its centre along −z from the +z side,
// y up, far enough that the bounding sphere fits the narrower field of view with a
// 5 % margin. The default when no camera is given.
Camera default_camera(const Box& bounds, int width, int height, double hfov_deg = 40.0);

// The camera of the command-line options: `eye`, `look_at` and `up` as given, where a
// missing `look_at` is the box centre and a missing `eye` sits at default_camera's
// distance from `look_at`, on the +z side (the +x side when `up` is along z).
Camera camera_from_view(const Box& bounds, int width, int height, double hfov_deg,
                        const Vec3* eye, const Vec3* look_at, const Vec3& up);

}  // namespace pyre
