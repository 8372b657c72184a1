#pragma once
// The checked stream buffer under pyre::AtomicFile (output_file.cpp): buffered writes
// to a file descriptor, each write(2) checked and the first failure kept (errno), so
// that an encoder that ignores its stream's state cannot hide a full disk.
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <streambuf>
#include <vector>

#include <sys/types.h>
#include <unistd.h>

namespace pyre::detail {

// Owns `fd` (closed by close() or the destructor). Seeking flushes and moves the
// descriptor. error(): the first failure's errno, 0 when none.
class CheckedFdBuffer : public std::streambuf {
  public:
    explicit CheckedFdBuffer(int fd) : fd_(fd), bytes_(std::size_t(1) << 16) { setp(bytes_.data(), bytes_.data() + bytes_.size()); }
    ~CheckedFdBuffer() override { close(); }

    int error() const { return error_; }
    int fd() const { return fd_; }
    bool flush_all() { return drain(pbase(), std::size_t(pptr() - pbase())) && reset(); }
    bool close() {
        if (fd_ < 0) return error_ == 0;
        const int fd = fd_;
        fd_ = -1;
        if (::close(fd) != 0 && error_ == 0) error_ = errno;
        return error_ == 0;
    }

  protected:
    int_type overflow(int_type c) override {
        if (!flush_all()) return traits_type::eof();
        if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
        *pptr() = traits_type::to_char_type(c);
        pbump(1);
        return c;
    }
    std::streamsize xsputn(const char* s, std::streamsize n) override {
        if (n <= epptr() - pptr()) {
            std::memcpy(pptr(), s, std::size_t(n));
            pbump(int(n));
            return n;
        }
        if (!flush_all() || !drain(s, std::size_t(n))) return 0;
        return n;
    }
    int sync() override { return flush_all() ? 0 : -1; }
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
        if (!flush_all()) return pos_type(off_type(-1));
        const int whence = dir == std::ios_base::beg ? SEEK_SET : dir == std::ios_base::cur ? SEEK_CUR : SEEK_END;
        const off_t at = ::lseek(fd_, off_t(off), whence);
        if (at < 0) {
            if (error_ == 0) error_ = errno;
            return pos_type(off_type(-1));
        }
        return pos_type(off_type(at));
    }
    pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
        return seekoff(off_type(pos), std::ios_base::beg, which);
    }

  private:
    bool reset() {
        setp(bytes_.data(), bytes_.data() + bytes_.size());
        return true;
    }
    bool drain(const char* p, std::size_t n) {
        if (error_ != 0) return false;
        if (fd_ < 0) {
            error_ = EBADF;
            return false;
        }
        while (n > 0) {
            const ssize_t w = ::write(fd_, p, n);
            if (w < 0 && errno == EINTR) continue;
            if (w <= 0) {
                error_ = w < 0 ? errno : EIO;
                return false;
            }
            p += w;
            n -= std::size_t(w);
        }
        return true;
    }

    int fd_;
    std::vector<char> bytes_;
    int error_ = 0;
};

}  // namespace pyre::detail
