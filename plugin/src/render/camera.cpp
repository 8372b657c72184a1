#include "pyre/render/camera.hpp"

#include "pyre/core/constants.hpp"
#include "pyre/core/error.hpp"
#include "pyre/core/invalid_parameter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace pyre {

namespace {
bool finite(const Vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
}  // namespace

Camera::Camera(const Vec3& eye, const Vec3& look_at, const Vec3& up, double hfov_deg,
               int width, int height)
    : eye_(eye), look_at_(look_at), up_hint_(up), hfov_deg_(hfov_deg), width_(width),
      height_(height) {
    if (width <= 0 || height <= 0)
        throw Error(ErrorKind::InvalidArgument,
                    "image size " + std::to_string(width) + "x" + std::to_string(height) +
                        ": width and height must be positive");
    if (!finite(eye) || !finite(look_at) || !finite(up))
        throw Error(ErrorKind::InvalidArgument, "camera: eye, look-at and up must be finite");
    if (!(hfov_deg > 0.0 && hfov_deg < 180.0)) {
        char fov[32];
        std::snprintf(fov, sizeof fov, "%g", hfov_deg);
        throw InvalidParameter("Camera::hfov_deg",
                               std::string(fov) + ": the horizontal field of view must lie in (0, 180) degrees");
    }
    const Vec3 view = look_at - eye;
    const double view_len = length(view);
    if (!(view_len > 0.0))
        throw InvalidParameter("Camera::eye, Camera::look_at", "coincide");
    // Beyond about 1e154 m the squared distance overflows: the direction would be 0.
    if (!std::isfinite(view_len) || !finite(view))
        throw InvalidParameter("Camera::eye, Camera::look_at", "lie too far apart (more than 1e150 m)");
    // Eq. 6 frame: f = normalize(look_at − eye), r = normalize(f × up), u = r × f.
    forward_ = view / view_len;
    const Vec3 side = cross(forward_, up);
    const double up_len = length(up);
    if (!(up_len > 0.0) || !(length(side) > 1e-9 * up_len))
        throw InvalidParameter("Camera::up", "zero or parallel to the view direction");
    right_ = normalize(side);
    up_ = cross(right_, forward_);
    tan_half_x_ = std::tan(0.5 * hfov_deg * constants::pi / 180.0);
    tan_half_y_ = tan_half_x_ * static_cast<double>(height) / static_cast<double>(width);
}

Ray Camera::screen_ray(double su, double sv) const {
    const Vec3 d = forward_ + right_ * (su * tan_half_x_) + up_ * (sv * tan_half_y_);
    return Ray{eye_, normalize(d)};
}

Ray Camera::pixel_ray(int i, int j) const {
    const double su = 2.0 * (i + 0.5) / width_ - 1.0;
    const double sv = 1.0 - 2.0 * (j + 0.5) / height_;
    return screen_ray(su, sv);
}

Camera default_camera(const Box& bounds, int width, int height, double hfov_deg) {
    const Vec3 centre = bounds.centre();
    const double radius = 0.5 * length(bounds.extent());
    const double tan_x = std::tan(0.5 * hfov_deg * constants::pi / 180.0);
    const double tan_y = tan_x * static_cast<double>(height) / std::max(1, width);
    const double half_angle = std::atan(std::min(tan_x, tan_y));
    const double distance = 1.05 * radius / std::sin(half_angle);
    return Camera(centre + Vec3(0.0, 0.0, distance), centre, Vec3(0.0, 1.0, 0.0), hfov_deg,
                  width, height);
}

Camera camera_from_view(const Box& bounds, int width, int height, double hfov_deg,
                        const Vec3* eye, const Vec3* look_at, const Vec3& up) {
    const Vec3 target = look_at ? *look_at : bounds.centre();
    if (eye) return Camera(*eye, target, up, hfov_deg, width, height);
    const Camera framing = default_camera(bounds, width, height, hfov_deg);
    const double distance = length(framing.eye() - framing.look_at());
    const double up_along_z = std::abs(up.z) / std::max(length(up), 1e-300);
    const Vec3 away = up_along_z > 0.9 ? Vec3(1.0, 0.0, 0.0) : Vec3(0.0, 0.0, 1.0);
    return Camera(target + away * distance, target, up, hfov_deg, width, height);
}

}  // namespace pyre
