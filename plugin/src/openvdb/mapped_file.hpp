#pragma once
// A read-only private mapping of a whole file (for vdb_reader.cpp, which parses a file
// in place through OpenVDB).
#include "io/file_window.hpp"

#include <cstddef>
#include <stdexcept>
#include <string>

#include <sys/mman.h>

namespace pyre::detail {

class MappedBytes {
  public:
    // Throws std::runtime_error with the reason (the caller names the file).
    explicit MappedBytes(const std::string& path) {
        const ReadableFile file(path);
        size_ = file.size();
        void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, file.fd(), 0);
        if (p == MAP_FAILED) throw std::runtime_error("cannot be mapped into memory");
        data_ = static_cast<char*>(p);
    }
    ~MappedBytes() { ::munmap(data_, size_); }
    MappedBytes(const MappedBytes&) = delete;
    MappedBytes& operator=(const MappedBytes&) = delete;
    char* data() const { return data_; }
    std::size_t size() const { return size_; }

  private:
    char* data_ = nullptr;
    std::size_t size_ = 0;
};

}  // namespace pyre::detail
