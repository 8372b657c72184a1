#pragma once
// Which colour space of the render's OCIO config a file's rgb emission is in, and the
// matrix that takes it there when the file's space belongs to another config
// (docs/colour.md, "Files from another config").
#include "pyre/colour/colour.hpp"
#include "pyre/colour/colour_pipeline.hpp"

#include <optional>
#include <string>

namespace pyre::cli {

// What a file records of its emission's colour (its metadata; empty when it does not say).
struct RecordedColour {
    std::string space;   // pyre:emission_colour_space / pyre:colour_space
    std::string config;  // pyre:ocio_config: "pyre built-in config" or a path
    std::string roles;   // pyre:emission_colour_space_roles: its interchange roles there
};

struct EmissionSpace {
    std::string space;               // a colour space of the render's config
    std::optional<Matrix3> convert;  // the file's values into `space` (none: as they are)
};

// In order: `source_space` (--source-space, when given); no recorded space: the config's
// scene_linear; the recorded space through the interchange roles both configs define,
// into scene_linear, when the file records another config pyre can read; the recorded
// space by name; the space of `here` that the recorded interchange role names. Throws
// pyre::Error(InvalidArgument) naming `input`, both configs and --source-space when none
// applies.
EmissionSpace emission_space(const ColourPipeline& here, const RecordedColour& recorded,
                             const std::string& source_space, const std::string& input);

}  // namespace pyre::cli
