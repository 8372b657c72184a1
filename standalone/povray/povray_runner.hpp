#pragma once
// Runs POV-Ray as a child process on a scene written by write_povray_scene.
#include "povray/pov_scene.hpp"

#include <string>

namespace pyre::povray {

struct PovRunResult {
    double wall_s = 0.0;   // process start to exit, as a user would time it
    std::string log_path;  // POV-Ray's stdout and stderr
};

// The povray executable: $PYRE_POVRAY if set, else `povray` on $PATH. Throws
// pyre::Error(External) saying how to install it when it cannot be found.
std::string find_povray();

// Runs scene.argv inside scene.directory, output to <directory>/povray.log. Throws
// pyre::Error(External) when povray is missing (with the install command), exits
// non-zero or is killed (with the end of its messages), or writes no image.
PovRunResult run_povray(const PovScene& scene);

}  // namespace pyre::povray
