#include "commands.hpp"
#include "pyre/error.hpp"

namespace pyre::cli {

CommandRun add_render_command(CLI::App& app, const GlobalOptions& /*global*/) {
    app.add_subcommand("render", "(not available in this build)");
    return [] () -> int {
        throw Error(ErrorKind::InvalidArgument, "'pyre render' is not available in this build");
    };
}

}  // namespace pyre::cli
