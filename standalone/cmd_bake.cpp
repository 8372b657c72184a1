#include "commands.hpp"
#include "pyre/error.hpp"

namespace pyre::cli {

CommandRun add_bake_command(CLI::App& app, const GlobalOptions& /*global*/) {
    app.add_subcommand("bake", "(not available in this build)");
    return [] () -> int {
        throw Error(ErrorKind::InvalidArgument, "'pyre bake' is not available in this build");
    };
}

}  // namespace pyre::cli
