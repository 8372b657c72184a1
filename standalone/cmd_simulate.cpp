#include "commands.hpp"
#include "pyre/error.hpp"

namespace pyre::cli {

CommandRun add_simulate_command(CLI::App& app, const GlobalOptions& /*global*/) {
    app.add_subcommand("simulate", "(not available in this build)");
    return [] () -> int {
        throw Error(ErrorKind::InvalidArgument, "'pyre simulate' is not available in this build");
    };
}

}  // namespace pyre::cli
