#include "pyre/core/memory_limit.hpp"

#include <cstdio>
#include <sys/resource.h>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace pyre {

namespace {

// A cgroup v1 limit this large means "no limit" (the kernel's PAGE_COUNTER_MAX).
constexpr std::uint64_t kUnlimited = std::uint64_t(1) << 62;

bool read_number(const std::string& path, std::uint64_t& value) {
    std::ifstream in(path);
    std::string text;
    if (!(in >> text) || text == "max") return false;
    try {
        std::size_t used = 0;
        const unsigned long long v = std::stoull(text, &used);
        if (used != text.size() || v >= kUnlimited) return false;
        value = v;
        return true;
    } catch (const std::exception&) {
        return false;
    }
}

std::uint64_t mem_available_bytes() {
    std::ifstream in("/proc/meminfo");
    std::string key, unit;
    std::uint64_t kib = 0;
    while (in >> key >> kib) {
        std::getline(in, unit);
        if (key == "MemAvailable:") return kib * 1024;
    }
    return 0;
}

// The least limit on `file` in the cgroup directory `dir` (under `mount`) and its
// ancestors up to the mount point.
void least_cgroup_limit(const std::string& mount, std::string dir, const char* file, std::uint64_t& least) {
    for (;;) {
        std::uint64_t v = 0;
        if (read_number(mount + dir + "/" + file, v) && v < least) least = v;
        if (dir.empty() || dir == "/") break;
        const std::size_t slash = dir.rfind('/');
        dir = slash == std::string::npos ? std::string() : dir.substr(0, slash);
    }
}

std::uint64_t cgroup_limit_bytes() {
    std::uint64_t least = kUnlimited;
    std::ifstream in("/proc/self/cgroup");
    std::string line;
    while (std::getline(in, line)) {
        // "hierarchy-id:controllers:path"; v2 is "0::path".
        const std::size_t a = line.find(':'), b = line.find(':', a + 1);
        if (a == std::string::npos || b == std::string::npos) continue;
        const std::string controllers = line.substr(a + 1, b - a - 1), path = line.substr(b + 1);
        if (controllers.empty()) {
            least_cgroup_limit("/sys/fs/cgroup", path, "memory.max", least);
        } else if (("," + controllers + ",").find(",memory,") != std::string::npos) {
            least_cgroup_limit("/sys/fs/cgroup/memory", path, "memory.limit_in_bytes", least);
        }
    }
    return least == kUnlimited ? 0 : least;
}

// A "Key: N kB" line of /proc/self/status, in bytes.
std::uint64_t status_bytes(const char* format) {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line)) {
        unsigned long kib = 0;
        if (std::sscanf(line.c_str(), format, &kib) == 1) return std::uint64_t(kib) * 1024;
    }
    return 0;
}

}  // namespace

namespace {
// The room the address-space limit (RLIMIT_AS, `ulimit -v`) leaves for resident memory:
// the limit less what the process maps beyond its resident set (libraries, thread
// stacks, allocator reserves). 0 when there is no such limit.
std::uint64_t address_space_room_bytes() {
    rlimit r{};
    if (getrlimit(RLIMIT_AS, &r) != 0 || r.rlim_cur == RLIM_INFINITY) return 0;
    const std::uint64_t mapped = status_bytes("VmSize: %lu kB"), resident = status_bytes("VmRSS: %lu kB");
    const std::uint64_t reserved = mapped > resident ? mapped - resident : 0;
    return std::uint64_t(r.rlim_cur) > reserved ? std::uint64_t(r.rlim_cur) - reserved : 1;
}
}  // namespace

MemoryLimit MemoryLimit::of_this_process(std::uint64_t requested_bytes, const std::string& requested_source) {
    MemoryLimit limit;
    const auto consider = [&](std::uint64_t bytes, const std::string& source) {
        if (bytes > 0 && (limit.bytes == 0 || bytes < limit.bytes)) limit = {bytes, source};
    };
    consider(mem_available_bytes(), "MemAvailable");
    consider(cgroup_limit_bytes(), "the cgroup's memory limit");
    consider(address_space_room_bytes(), "room under the address-space limit (ulimit -v)");
    consider(requested_bytes, requested_source);
    return limit;
}

std::uint64_t resident_bytes_of_this_process() { return status_bytes("VmRSS: %lu kB"); }
std::uint64_t peak_resident_bytes_of_this_process() { return status_bytes("VmHWM: %lu kB"); }

std::string format_bytes(std::uint64_t bytes) {
    const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
    double v = double(bytes);
    int u = 0;
    while (v >= 1024.0 && u < 4) {
        v /= 1024.0;
        ++u;
    }
    char text[32];
    std::snprintf(text, sizeof text, u > 0 && v < 10.0 ? "%.1f %s" : "%.0f %s", v, units[u]);
    return text;
}

void require_memory(const std::string& what, std::uint64_t needed_bytes, const MemoryLimit& limit, ErrorKind kind) {
    if (limit.bytes == 0 || needed_bytes <= limit.bytes) return;
    throw Error(kind, what + " needs about " + format_bytes(needed_bytes) + " of memory, more than the " +
                          format_bytes(limit.bytes) + " " + limit.source + " allows");
}

}  // namespace pyre
