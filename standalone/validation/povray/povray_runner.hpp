#pragma once
// Runs POV-Ray as a child process on a scene written by write_povray_scene.
#include "validation/povray/pov_scene.hpp"

#include <string>
#include <vector>

namespace pyre::povray {

struct PovRunResult {
    double wall_s = 0.0;   // process start to exit, as a user would time it
    std::string log_path;  // POV-Ray's stdout and stderr
};

// A child process run to completion.
struct ProcessRun {
    double wall_s = 0.0;  // from fork to exit
    int status = 0;       // as waitpid reports it
};

// Runs `exe` with `argv` (argv[0] included) inside `directory`, stdout and stderr to
// `log_path`, stdin from /dev/null: fork and execv, no shell. Throws
// pyre::Error(External) when the process cannot be started or waited for.
ProcessRun run_process(const std::string& exe, const std::vector<std::string>& argv,
                       const std::string& directory, const std::string& log_path);

// The povray executable: $PYRE_POVRAY if set, else `povray` on $PATH. Throws
// pyre::Error(External) saying how to install it when it cannot be found.
std::string find_povray();

// Runs scene.argv inside scene.directory, output to <directory>/povray.log. Throws
// pyre::Error(External) when povray is missing (with the install command), exits
// non-zero or is killed (with the end of its messages), or writes no image.
PovRunResult run_povray(const PovScene& scene);

}  // namespace pyre::povray
