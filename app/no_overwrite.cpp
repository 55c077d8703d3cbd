#include "app/no_overwrite.hpp"

#include <fmt/format.h>
#include <sys/stat.h>

#include <filesystem>

#include "core/base/key_table.hpp"

namespace seqalloc::cli {

namespace fs = std::filesystem;

namespace {
// The canonical name of a file that may not exist yet (weakly_canonical alone leaves a relative
// name whose first part does not exist relative).
fs::path canonical_name(const std::string& p, std::error_code& ec) {
    const fs::path abs = fs::absolute(p, ec);
    return ec ? fs::path() : fs::weakly_canonical(abs, ec);
}

// The files an input stands for: itself, and a database's side files.
std::vector<std::string> files_of(const ReadPath& in) {
    if (!in.database) return {in.path};
    std::vector<std::string> out{in.path};
    // SQLite names the side files after the file a symlink points to.
    std::error_code ec;
    const std::string real = canonical_name(in.path, ec).string();
    for (const std::string& base : {in.path, ec ? in.path : real})
        for (const char* side : {"-wal", "-shm", "-journal"}) out.push_back(base + side);
    return out;
}

// Whether a and b are one file: one device and inode when both exist, else one canonical name.
bool same_file(const std::string& a, const std::string& b) {
    struct stat sa {
    }, sb{};
    const bool ea = ::stat(a.c_str(), &sa) == 0, eb = ::stat(b.c_str(), &sb) == 0;
    if (ea && eb) return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    if (ea != eb) return false;
    std::error_code e1, e2;
    const fs::path ca = canonical_name(a, e1), cb = canonical_name(b, e2);
    return !e1 && !e2 && ca == cb;
}

[[noreturn]] void refuse(const char* out_field, const std::string& out, const ReadPath& in,
                         const std::string& file) {
    const std::string which =
        file == in.path ? std::string() : fmt::format(" (its {})", keys::escaped(file));
    throw InputError(fmt::format("{} {}: would write over {} {}{}, which this command reads",
                                 out_field, keys::escaped(out), in.field, keys::escaped(in.path),
                                 which));
}
void refuse_special(const char* out_field, const std::string& out, const std::string& file) {
    struct stat s {};
    if (::stat(file.c_str(), &s) != 0 || S_ISREG(s.st_mode) || S_ISDIR(s.st_mode)) return;
    const char* kind = S_ISFIFO(s.st_mode)                        ? "a FIFO"
                       : S_ISCHR(s.st_mode) || S_ISBLK(s.st_mode) ? "a device"
                                                                  : "a socket";
    throw InputError(fmt::format("{} {}: {} is {}, not a regular file; name a new file", out_field,
                                 keys::escaped(out), keys::escaped(file), kind));
}
}  // namespace

void refuse_overwriting_inputs(const char* out_field, const std::string& out,
                               const std::vector<std::string>& written,
                               const std::vector<ReadPath>& inputs) {
    // An output that is a device, a FIFO or a socket is refused: the rename of a .partial
    // would replace the node (as root: /dev/null), and opening a FIFO blocks.
    for (const auto& w : written) refuse_special(out_field, out, w);
    for (const auto& in : inputs)
        for (const auto& file : files_of(in))
            for (const auto& w : written)
                if (same_file(w, file)) refuse(out_field, out, in, file);
}

void refuse_folder_over_inputs(const char* out_field, const std::string& folder,
                               const std::function<bool(const std::string&)>& writes,
                               const std::vector<ReadPath>& inputs) {
    refuse_overwriting_inputs(out_field, folder, {folder}, inputs);
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(folder, ec))
        if (writes(entry.path().filename().string()))
            refuse_special(out_field, folder, entry.path().string());
    ec.clear();
    const fs::path dir = canonical_name(folder, ec);
    for (const auto& in : inputs)
        for (const auto& file : files_of(in)) {
            // By name: an input inside the folder under a name the command writes there.
            std::error_code e;
            const fs::path f = canonical_name(file, e);
            if (!ec && !e && f.parent_path() == dir && writes(f.filename().string()) &&
                fs::exists(f, e))
                refuse(out_field, folder, in, file);
            // By inode: a file the command would write that is an input under another name.
            for (const auto& entry : fs::directory_iterator(folder, e))
                if (writes(entry.path().filename().string()) &&
                    same_file(entry.path().string(), file))
                    refuse(out_field, folder, in, file);
        }
}

}  // namespace seqalloc::cli
