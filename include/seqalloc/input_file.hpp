// seqalloc/input_file.hpp — the one way every input file is opened: scenario and campaign
// files, models, plugins, databases. Header-only and part of the plugin API, so that a policy
// reading a file it is given (the DQN's model) checks it as the CLI does.
//
// A FIFO named as an input would block the open (or the first read) forever, a device such as
// /dev/zero never ends, and a folder reads as an empty file: only a regular file is an input.
// The check cannot block and cannot be raced: the file is opened with O_NONBLOCK (which returns
// at once on a FIFO), what was opened is checked with fstat, and only then is O_NONBLOCK
// cleared. A check by name (stat, then open) would let the name change in between.
//
//   InputFile f = InputFile::open(path);
//   if (!f.ok()) throw InputError(what + ": " + f.problem());  // "not a regular file (a FIFO)"
//   std::string text;
//   if (!f.read_all(text, kMaxInputBytes)) throw ...;          // larger than the limit
#pragma once
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>

namespace seqalloc {

class InputFile {
public:
    // Opens `path` for reading when it names a regular file (a symbolic link to one is one);
    // otherwise ok() is false and problem() says why.
    static InputFile open(const std::string& path) {
        InputFile f;
        f.fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
        if (f.fd_ < 0) {
            const int err = errno;
            f.missing_ = err == ENOENT || err == ENOTDIR;
            f.problem_ = f.missing_ ? "no such file" : "not readable: " + errno_text(err);
            return f;
        }
        struct stat st {};
        if (::fstat(f.fd_, &st) != 0) {
            f.problem_ = "not readable: " + errno_text(errno);
        } else if (!S_ISREG(st.st_mode)) {
            f.problem_ = S_ISDIR(st.st_mode)    ? "not a file (a folder)"
                         : S_ISFIFO(st.st_mode) ? "not a regular file (a FIFO)"
                         : S_ISSOCK(st.st_mode) ? "not a regular file (a socket)"
                                                : "not a regular file (a device)";
        } else if (::fcntl(f.fd_, F_SETFL, ::fcntl(f.fd_, F_GETFL) & ~O_NONBLOCK) != 0) {
            f.problem_ = "not readable: " + errno_text(errno);
        } else {
            f.size_ = static_cast<std::uint64_t>(st.st_size);
            return f;
        }
        f.close();
        return f;
    }

    // "" when `path` is a regular file that can be read, else why not (the file is closed
    // again: for names that a library opens itself, e.g. SQLite databases and dlopen).
    static std::string problem_of(const std::string& path) { return open(path).problem(); }

    InputFile() = default;
    InputFile(InputFile&& o) noexcept
        : fd_(std::exchange(o.fd_, -1)),
          size_(o.size_),
          missing_(o.missing_),
          problem_(std::move(o.problem_)) {}
    InputFile& operator=(InputFile&& o) noexcept {
        if (this != &o) {
            close();
            fd_ = std::exchange(o.fd_, -1);
            size_ = o.size_;
            missing_ = o.missing_;
            problem_ = std::move(o.problem_);
        }
        return *this;
    }
    InputFile(const InputFile&) = delete;
    InputFile& operator=(const InputFile&) = delete;
    ~InputFile() { close(); }

    bool ok() const noexcept { return fd_ >= 0; }
    bool missing() const noexcept { return missing_; }  // nothing of that name
    const std::string& problem() const noexcept { return problem_; }
    int fd() const noexcept { return fd_; }
    std::uint64_t size() const noexcept { return size_; }  // at the open (fstat)

    // Appends up to `n` bytes from the current position to `out`; the number read (less at
    // the end of the file). -1 on a read error (problem() says which).
    long long read(std::string& out, std::uint64_t n) {
        std::uint64_t got = 0;
        char buf[1 << 16];
        while (got < n) {
            const std::uint64_t want = std::min<std::uint64_t>(sizeof buf, n - got);
            const ssize_t r = ::read(fd_, buf, static_cast<std::size_t>(want));
            if (r < 0 && errno == EINTR) continue;
            if (r < 0) {
                problem_ = "not readable: " + errno_text(errno);
                return -1;
            }
            if (r == 0) break;
            out.append(buf, static_cast<std::size_t>(r));
            got += static_cast<std::uint64_t>(r);
        }
        return static_cast<long long>(got);
    }

    // The rest of the file into `out`; false when it holds more than `limit` bytes (then
    // nothing beyond limit + 1 bytes was read) or a read failed (problem() is set).
    bool read_all(std::string& out, std::uint64_t limit) {
        if (size_ > limit) return false;  // checked before reading: no allocation
        out.reserve(out.size() + static_cast<std::size_t>(size_));
        const long long got = read(out, limit + 1);
        return got >= 0 && static_cast<std::uint64_t>(got) <= limit;
    }

private:
    static std::string errno_text(int err) { return std::strerror(err); }
    void close() noexcept {
        if (fd_ >= 0) ::close(fd_);
        fd_ = -1;
    }

    int fd_ = -1;
    std::uint64_t size_ = 0;
    bool missing_ = false;
    std::string problem_;
};

}  // namespace seqalloc
