#pragma once
// The checks every VDB read starts with, whichever reader decodes the file.
#include <string>

namespace pyre::detail {

// Throws pyre::Error(InputFile) naming `path` when it does not exist, is a directory,
// cannot be opened, or does not start with OpenVDB's magic number.
void require_vdb_file(const std::string& path);

}  // namespace pyre::detail
