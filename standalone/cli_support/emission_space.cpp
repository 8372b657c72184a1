#include "cli_support/emission_space.hpp"

#include "pyre/core/error.hpp"

#include <fmt/format.h>

#include <sstream>

namespace pyre::cli {

EmissionSpace emission_space(const ColourPipeline& here, const RecordedColour& recorded,
                             const std::string& source_space, const std::string& input) {
    if (!source_space.empty()) return {here.require_emission_space(source_space, "--source-space"), std::nullopt};
    const std::string& space = recorded.space;
    if (space.empty()) return {here.scene_linear_space(), std::nullopt};
    const std::string& config = recorded.config;
    bool config_read = false;
    if (!config.empty() && config != here.description()) {
        const std::optional<ColourPipeline> source = ColourPipeline::recorded(config);
        config_read = source.has_value();
        if (source && source->has_colour_space(space)) {
            const std::string target = here.scene_linear_space();
            return {target, here.matrix_from_config(*source, space, target)};
        }
    }
    if (here.has_colour_space(space)) return {here.require_emission_space(space, "the file's colour space"), std::nullopt};
    std::stringstream roles(recorded.roles);
    for (std::string role; std::getline(roles, role, ',');)
        if (const std::string named = here.role_colour_space(role); !named.empty()) return {named, std::nullopt};
    std::string spaces;
    for (const std::string& name : here.emission_space_names()) spaces += (spaces.empty() ? "'" : ", '") + name + "'";
    throw Error(ErrorKind::InvalidArgument,
                fmt::format("{}: its emission is in colour space '{}'{}, which OCIO config '{}' does not have{}; give "
                            "--source-space NAME, the space of this config its values are in (one of {})",
                            input, space, config.empty() ? "" : " of OCIO config '" + config + "'",
                            here.description(),
                            config.empty() ? ""
                            : config_read  ? " (and the file at that path now has no such space)"
                                           : " (and that config cannot be read here)",
                            spaces));
}

}  // namespace pyre::cli
