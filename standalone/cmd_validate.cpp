#include "commands.hpp"
#include "pyre/error.hpp"

namespace pyre::cli {

CommandRun add_validate_command(CLI::App& app, const GlobalOptions& /*global*/) {
    app.add_subcommand("validate", "(not available in this build)");
    return [] () -> int {
        throw Error(ErrorKind::InvalidArgument, "'pyre validate' is not available in this build");
    };
}

}  // namespace pyre::cli
