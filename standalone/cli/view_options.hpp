#pragma once
// The camera options `pyre export povray` and `pyre validate povray` share with
// `pyre render`: --width --height --eye --look-at --up --fov.
#include "cli/number_checks.hpp"
#include "pyre/render/camera.hpp"

#include <CLI/CLI.hpp>

#include <vector>

namespace pyre::povray {

struct ViewOptions {
    int width = 512;
    int height = 512;
    std::vector<double> eye, look_at;  // empty: default_camera's framing / the box centre
    std::vector<double> up{0.0, 1.0, 0.0};
    double fov_deg = 40.0;

    void add_to(CLI::App* app) {
        app->add_option("--width", width, "Image width in pixels (default 512)")->check(cli::PositiveNumber);
        app->add_option("--height", height, "Image height in pixels (default 512)")->check(cli::PositiveNumber);
        app->add_option("--eye", eye, "Camera position X,Y,Z in metres (default: frames the volume from +z)")
            ->expected(3)->delimiter(',');
        app->add_option("--look-at", look_at, "Point the camera looks at, X,Y,Z (default: the volume's centre)")
            ->expected(3)->delimiter(',');
        app->add_option("--up", up, "Up direction X,Y,Z (default 0,1,0)")->expected(3)->delimiter(',');
        app->add_option("--fov", fov_deg, "Horizontal field of view over the full width, degrees (default 40)");
    }

    // The camera for a medium with world box `bounds`, as `pyre render` makes it
    // (camera_from_view).
    Camera camera_for(const Box& bounds) const {
        const auto v = [](const std::vector<double>& a) { return Vec3(a[0], a[1], a[2]); };
        const Vec3 eye_v = eye.empty() ? Vec3() : v(eye);
        const Vec3 look_v = look_at.empty() ? Vec3() : v(look_at);
        return camera_from_view(bounds, width, height, fov_deg, eye.empty() ? nullptr : &eye_v,
                                look_at.empty() ? nullptr : &look_v, v(up));
    }
};

}  // namespace pyre::povray
