#pragma once
// A read-only private mapping of a whole file (for the readers that parse a file in
// place: vdb_reader.cpp through OpenVDB, vdb_decoder.cpp without it), with the file
// kept open for reads beside the mapping (FileWindow).
#include <cstddef>
#include <stdexcept>
#include <string>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace pyre::detail {

class MappedBytes {
  public:
    // Throws std::runtime_error with the reason (the caller names the file).
    explicit MappedBytes(const std::string& path) {
        fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd_ < 0) throw std::runtime_error("cannot be opened for reading");
        struct stat st {};
        if (::fstat(fd_, &st) != 0 || st.st_size <= 0) {
            ::close(fd_);
            throw std::runtime_error("cannot read its size");
        }
        size_ = static_cast<std::size_t>(st.st_size);
        void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd_, 0);
        if (p == MAP_FAILED) {
            ::close(fd_);
            throw std::runtime_error("cannot be mapped into memory");
        }
        data_ = static_cast<char*>(p);
    }
    ~MappedBytes() {
        ::munmap(data_, size_);
        ::close(fd_);
    }
    MappedBytes(const MappedBytes&) = delete;
    MappedBytes& operator=(const MappedBytes&) = delete;
    char* data() const { return data_; }
    std::size_t size() const { return size_; }
    int fd() const { return fd_; }

  private:
    int fd_ = -1;
    char* data_ = nullptr;
    std::size_t size_ = 0;
};

}  // namespace pyre::detail
