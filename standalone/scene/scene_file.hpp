#pragma once
// Scene files: TOML <-> pyre::sim::Scene. Every key carries its unit in its name
// (`cell_size_m`, `flame_speed_m_per_s`) or is dimensionless and documented in
// docs/scenes.md. Unknown keys and out-of-range values are errors naming the file,
// line, key and allowed range. Keys left out take the values of the embedded
// default scene (scenes/default.toml), so a scene file states only what differs; a
// `[[source]]` list replaces the default burner.
#include "sim/scene.hpp"

#include <string>
#include <string_view>

namespace pyre::sim {

// Reads and checks the scene file at `path`. Throws pyre::Error(InputFile) when it
// is missing, unreadable or not valid TOML, and pyre::Error(InvalidArgument) for an
// unknown key, a value of the wrong type or out of range (message:
// "FILE:LINE:COL: KEY ...").
Scene load_scene_file(const std::string& path);

// Same, from TOML text; `source_name` names it in error messages.
Scene parse_scene(std::string_view toml_text, const std::string& source_name);

// The embedded default scene (scenes/default.toml compiled into the binary).
std::string_view default_scene_text();
Scene default_scene();

// Every parameter of `scene` as a scene file that parses back to an identical
// Scene (numbers written in shortest round-trip form). Recorded in VDB metadata
// and checkpoints.
std::string scene_to_toml(const Scene& scene);

// Name of the embedded default scene in messages and metadata.
inline constexpr const char* kEmbeddedSceneName = "<embedded default scene>";

}  // namespace pyre::sim
