#pragma once
// A POV-Ray 3.7 scene that renders a DenseVolume as emission–absorption media with the
// settings measured to match the exact integral (docs/povray.md): 16-bit padded df3
// fields, method 2 / 256 intervals / jitter 0, pyre's camera, linear EXR output.
#include "validation/povray/dense_volume.hpp"
#include "pyre/render/camera.hpp"

#include <string>
#include <vector>

namespace pyre::povray {

// The longest POV-Ray step (voxels) automatic sampling allows: measured on a simulation
// frame, 0.57 voxel left 0.06 % mean error against pyre at ¼ voxel, 0.28 voxel 0.036 %.
inline constexpr double kAutoMaxStepVoxels = 0.3;

struct PovSettings {
    int intervals = 256;  // per medium; 256 is POV-Ray's limit
    int samples = 0;      // per interval; 0: enough to keep POV's step <= kAutoMaxStepVoxels
    int threads = 0;      // +WT; 0: OpenMP's thread count
};

// What write_povray_scene produced, all inside `directory`.
struct PovScene {
    std::string directory;
    std::string scene_file = "scene.pov";
    std::string image_file = "povray.exr";
    std::string script_file = "run.sh";
    std::vector<std::string> argv;  // the povray command, run inside `directory`
    int samples = 1;                // the samples per interval chosen
    double max_step_voxels = 0.0;   // POV's longest step along the box diagonal, in voxels

    std::string command_line() const;  // argv joined, as for a shell
    std::string image_path() const;
};

// Writes emission_{r,g,b}.df3 and sigma_a.df3 (fields that are zero everywhere are left
// out; negative emission goes to emission_<c>_negative.df3, rendered with negated
// emission), scene.pov reproducing `camera` exactly (eye, look-at, up, horizontal fov over
// the full width, pixel centres, row 0 on top) with the povray command line in a
// comment, and run.sh, into `directory` (which must exist). `source` names the input
// in the scene's header comment.
PovScene write_povray_scene(const DenseVolume& volume, const Camera& camera,
                            const std::string& directory, const PovSettings& settings,
                            const std::string& source);

}  // namespace pyre::povray
