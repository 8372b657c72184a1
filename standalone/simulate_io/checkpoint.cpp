#include "simulate_io/checkpoint.hpp"

#include "pyre/core/error.hpp"
#include "pyre/core/output_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <zlib.h>

namespace fs = std::filesystem;

namespace pyre::cli {
namespace {

// Version 2: the header lines and the scene, then `state_bytes`, `state_crc32` and
// `header_crc32` (CRC-32 of every byte before that line), then "state" and the state.
constexpr const char* kMagic = "pyre-checkpoint 2";

std::uint32_t crc32_of(const char* data, std::size_t n) {
    uLong crc = ::crc32(0L, Z_NULL, 0);
    while (n > 0) {
        const uInt chunk = uInt(std::min<std::size_t>(n, 1u << 30));
        crc = ::crc32(crc, reinterpret_cast<const Bytef*>(data), chunk);
        data += chunk;
        n -= chunk;
    }
    return std::uint32_t(crc);
}

Error unusable(const std::string& path, const std::string& why) {
    return Error(ErrorKind::InputFile, fmt::format("{}: not a usable pyre checkpoint ({}); the frames already "
                                                   "written are valid: remove it, or run without --resume",
                                                   path, why));
}

// A checkpoint file read whole and verified: its header and the solver state's bytes.
struct CheckpointFile {
    CheckpointInfo info;
    std::string bytes;        // the whole file
    std::size_t state_pos = 0;  // the state's first byte in `bytes`
};

CheckpointFile read_verified(const std::string& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw unusable(path, "not a regular file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(ErrorKind::InputFile, fmt::format("{}: cannot open checkpoint", path));
    CheckpointFile f;
    const auto size = fs::file_size(path, ec);
    if (ec) throw unusable(path, "its size cannot be read");
    f.bytes.resize(size);
    if (!in.read(f.bytes.data(), std::streamsize(size))) throw unusable(path, "it cannot be read whole");

    std::size_t pos = 0;
    const auto line = [&](const char* what) {
        const auto end = f.bytes.find('\n', pos);
        if (end == std::string::npos || end - pos > 4096) throw unusable(path, fmt::format("truncated at {}", what));
        std::string text = f.bytes.substr(pos, end - pos);
        pos = end + 1;
        return text;
    };
    const auto value_of = [&](const std::string& key) {
        const std::string text = line(key.c_str());
        if (text.compare(0, key.size() + 1, key + "=") != 0)
            throw unusable(path, fmt::format("expected '{}=' but found '{}'", key, text.substr(0, 60)));
        return text.substr(key.size() + 1);
    };
    const auto integer = [&](const std::string& key, unsigned long long limit) {
        const std::string v = value_of(key);
        char* end = nullptr;
        errno = 0;
        const unsigned long long n = std::strtoull(v.c_str(), &end, 10);
        if (v.empty() || v[0] == '-' || *end != '\0' || errno != 0 || n > limit)
            throw unusable(path, fmt::format("'{}' is malformed or out of range", key));
        return n;
    };
    const std::string magic = line("the header");
    if (magic == "pyre-checkpoint 1") throw unusable(path, "written by an older pyre (format 1, no checksums)");
    if (magic != kMagic) throw unusable(path, "wrong header");
    const std::string white = value_of("adapting_white_K");
    char* end = nullptr;
    f.info.adapting_white_K = std::strtod(white.c_str(), &end);  // hexadecimal float: exact
    // The range sequence_adapting_white_K gives and a scene's adapt_white_K allows.
    if (white.empty() || *end != '\0' || !(f.info.adapting_white_K >= 1000.0 && f.info.adapting_white_K <= 25000.0))
        throw unusable(path, "'adapting_white_K' is not a temperature in [1000, 25000] K");
    f.info.frames_done = int(integer("frames_done", 1u << 30));
    f.info.threads = int(integer("threads", 1u << 20));
    const std::size_t scene_bytes = std::size_t(integer("scene_bytes", size));  // bounded by the file
    if (scene_bytes > size - pos) throw unusable(path, "truncated in the scene");
    f.info.scene_toml = f.bytes.substr(pos, scene_bytes);
    pos += scene_bytes;
    const std::size_t state_bytes = std::size_t(integer("state_bytes", size));
    const auto crc = [&](const std::string& key) {
        const std::string v = value_of(key);
        if (v.size() != 8 || v.find_first_not_of("0123456789abcdef") != std::string::npos)
            throw unusable(path, fmt::format("'{}' is malformed", key));
        return std::uint32_t(std::stoul(v, nullptr, 16));
    };
    const std::uint32_t state_crc = crc("state_crc32");
    const std::size_t header_end = pos;
    if (crc("header_crc32") != crc32_of(f.bytes.data(), header_end))
        throw unusable(path, "the header's checksum does not match: the file is damaged");
    if (line("the state marker") != "state") throw unusable(path, "no state marker");
    if (state_bytes != size - pos)
        throw unusable(path, fmt::format("the state should hold {} bytes but {} follow", state_bytes, size - pos));
    if (crc32_of(f.bytes.data() + pos, state_bytes) != state_crc)
        throw unusable(path, "the solver state's checksum does not match: the file is damaged");
    f.state_pos = pos;
    return f;
}

}  // namespace

std::string checkpoint_dir(const std::string& out_dir) { return (fs::path(out_dir) / ".checkpoint").string(); }
std::string checkpoint_path(const std::string& out_dir) {
    return (fs::path(checkpoint_dir(out_dir)) / "state.pyrecp").string();
}

bool has_checkpoint(const std::string& out_dir) { return fs::exists(checkpoint_path(out_dir)); }

void write_checkpoint(const std::string& out_dir, const CheckpointInfo& info, const sim::FireSolver& solver) {
    const std::string path = checkpoint_path(out_dir);
    std::error_code ec;
    fs::create_directories(checkpoint_dir(out_dir), ec);
    if (ec) throw Error(ErrorKind::OutputFile, fmt::format("{}: cannot create checkpoint directory: {}",
                                                          checkpoint_dir(out_dir), ec.message()));
    std::ostringstream state;
    solver.save_state(state);
    const std::string state_bytes = std::move(state).str();
    std::string header = fmt::format("{}\nadapting_white_K={:a}\nframes_done={}\nthreads={}\nscene_bytes={}\n",
                                     kMagic, info.adapting_white_K, info.frames_done, info.threads,
                                     info.scene_toml.size());
    header += info.scene_toml;
    header += fmt::format("state_bytes={}\nstate_crc32={:08x}\n", state_bytes.size(),
                          crc32_of(state_bytes.data(), state_bytes.size()));
    header += fmt::format("header_crc32={:08x}\nstate\n", crc32_of(header.data(), header.size()));
    AtomicFile file(path);
    file.stream().write(header.data(), std::streamsize(header.size()));
    file.stream().write(state_bytes.data(), std::streamsize(state_bytes.size()));
    file.commit();
}

CheckpointInfo read_checkpoint_info(const std::string& out_dir) {
    return read_verified(checkpoint_path(out_dir)).info;
}

void load_checkpoint_state(const std::string& out_dir, sim::FireSolver& solver) {
    const std::string path = checkpoint_path(out_dir);
    CheckpointFile f = read_verified(path);
    std::istringstream in(f.bytes.substr(f.state_pos));
    f.bytes.clear();
    try {
        solver.load_state(in);
    } catch (const Error& e) {
        throw unusable(path, fmt::format("cannot load the solver state: {}", e.what()));
    }
}

}  // namespace pyre::cli
