// plugins/python/trusted_folder.hpp — may a folder go first on sys.path?
//
//   if (const std::string why = untrusted_reason("/usr/local/lib/python3.11/dist-packages");
//       !why.empty()) { /* not added; `why` goes into the error if the import then fails */ }
//
// A folder first on sys.path decides what every later import runs, so only one that nobody
// else can write is taken: the folder, its `seqalloc` package folder and what that holds are
// owned by this user or root and not writable by others, and so is every folder above it up to
// /, except that one above may be world-writable with the sticky bit (as /tmp): others cannot
// rename or remove what they do not own in it. Symbolic links are followed first, so the
// folders checked are the ones the files are read from.
#pragma once
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace seqalloc_python {

// Empty when `st` (of `p`) is owned by this user or root and not writable by others (with
// `sticky_ok`, writable by others with the sticky bit is also fine); else why not.
inline std::string unsafe_owner_or_mode(const std::filesystem::path& p, const struct stat& st,
                                        bool sticky_ok) {
    if (st.st_uid != geteuid() && st.st_uid != 0)
        return p.string() + " belongs to another user (uid " + std::to_string(st.st_uid) + ")";
    if ((st.st_mode & S_IWOTH) && !(sticky_ok && S_ISDIR(st.st_mode) && (st.st_mode & S_ISVTX))) {
        char mode[8];
        std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
        return p.string() + " is writable by every user (mode " + mode + ")";
    }
    return {};
}

// Empty when `dir` may go first on sys.path (the rule above); else why not, one line.
inline std::string untrusted_reason(const std::filesystem::path& dir) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path real = fs::canonical(dir, ec);
    if (ec) return dir.string() + ": " + ec.message();
    struct stat st {};
    const fs::path package = real / "seqalloc";
    for (const fs::path& p : {real, package}) {
        if (::stat(p.c_str(), &st) != 0) return p.string() + ": cannot be read";
        if (std::string why = unsafe_owner_or_mode(p, st, false); !why.empty()) return why;
    }
    for (const auto& entry : fs::directory_iterator(package, ec)) {
        if (::stat(entry.path().c_str(), &st) != 0) return entry.path().string() + ": unreadable";
        if (std::string why = unsafe_owner_or_mode(entry.path(), st, false); !why.empty())
            return why;
    }
    if (ec) return package.string() + ": " + ec.message();
    for (fs::path p = real.parent_path();; p = p.parent_path()) {
        if (::stat(p.c_str(), &st) != 0) return p.string() + ": cannot be read";
        if (std::string why = unsafe_owner_or_mode(p, st, true); !why.empty()) return why;
        if (p == p.root_path()) break;
    }
    return {};
}

}  // namespace seqalloc_python
