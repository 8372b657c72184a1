#include "io/vdb_probe.hpp"

#include "pyre/core/error.hpp"

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace pyre::detail {

void require_vdb_file(const std::string& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(ErrorKind::InputFile, path + ": no such file");
    if (fs::is_directory(path, ec))
        throw Error(ErrorKind::InputFile, path + ": is a directory, not a VDB file");
    // A FIFO or device would block or never end: only regular files are read.
    if (!fs::is_regular_file(path, ec))
        throw Error(ErrorKind::InputFile, path + ": not a regular file (a FIFO, device or socket); pyre reads "
                                                 "VDB files only");
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw Error(ErrorKind::InputFile, path + ": cannot be opened for reading");
    char magic[4] = {};
    probe.read(magic, 4);
    // OpenVDB files start with the 32-bit magic number 0x56444220 ("VDB " little-endian).
    if (probe.gcount() < 4 || magic[0] != 0x20 || magic[1] != 0x42 || magic[2] != 0x44 ||
        magic[3] != 0x56)
        throw Error(ErrorKind::InputFile, path + ": not an OpenVDB file (bad magic number)");
}

}  // namespace pyre::detail
