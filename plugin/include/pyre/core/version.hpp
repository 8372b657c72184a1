#pragma once

namespace pyre {
// pyre's version, "MAJOR.MINOR.PATCH", as written into file metadata.
const char* version_string();
}  // namespace pyre
