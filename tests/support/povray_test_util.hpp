#pragma once
// Helpers for the POV-Ray tests: scratch directories, an independent camera-ray and
// ray–box oracle written from the documented conventions, running the pyre command.
#include "support/scratch_dir.hpp"
#include "pyre/render/camera.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace test_util {

namespace fs = std::filesystem;

using pyre::test::scratch_dir;

inline std::string read_text(const fs::path& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

inline bool exists(const fs::path& p) { return fs::exists(p); }

// The chord of pixel (i, j)'s ray through the box [lo, hi], from docs/povray.md's camera:
// f = normalize(look_at − eye), r = normalize(f × up), u = r × f, direction
// f + (2(i+½)/W − 1)·tan(hfov/2)·r + (1 − 2(j+½)/H)·tan(hfov/2)·(H/W)·u (unit here).
struct Chord {
    pyre::Vec3 origin, direction;
    double t0 = 0.0, t1 = 0.0;  // t1 <= t0: the ray misses
};

inline Chord chord(const pyre::Camera& cam, int i, int j, const pyre::Vec3& lo, const pyre::Vec3& hi) {
    using namespace pyre;
    const Vec3 f = normalize(cam.look_at() - cam.eye());
    const Vec3 r = normalize(cross(f, cam.up_hint()));
    const Vec3 u = cross(r, f);
    const double tx = std::tan(0.5 * cam.hfov_deg() * 3.14159265358979323846 / 180.0);
    const double W = cam.width(), H = cam.height();
    const Vec3 d = normalize(f + r * ((2.0 * (i + 0.5) / W - 1.0) * tx) + u * ((1.0 - 2.0 * (j + 0.5) / H) * tx * H / W));
    Chord c{cam.eye(), d, 0.0, 1e300};
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0) {
            if (c.origin[a] < lo[a] || c.origin[a] > hi[a]) c.t1 = -1.0;
            continue;
        }
        double ta = (lo[a] - c.origin[a]) / d[a], tb = (hi[a] - c.origin[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        c.t0 = std::max(c.t0, ta);
        c.t1 = std::min(c.t1, tb);
    }
    return c;
}

// Runs a shell command line; returns its exit code (-1 when it did not exit normally).
inline int run_shell(const std::string& command) {
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace test_util
