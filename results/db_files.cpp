#include "results/db_files.hpp"

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

#include "core/base/key_table.hpp"

namespace seqalloc {

namespace fs = std::filesystem;

void check_db_name(const std::string& path, const char* field) {
    if (path.empty()) throw InputError(fmt::format("{}: must name a file", field));
    if (path == ":memory:" || path.rfind("file:", 0) == 0)
        throw InputError(fmt::format(
            "{} {}: must name a file (not :memory: or a file: URI, which keep nothing or "
            "bypass the checks; ./{} for a file of that name)",
            field, keys::escaped(path), keys::escaped(path)));
}

namespace {
// Bytes 18 and 19 of a database header are 2 in WAL mode.
bool wal_header(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    char head[20] = {};
    return in.read(head, sizeof head) && head[18] == 2 && head[19] == 2;
}
}  // namespace

bool read_immutable(const std::string& path) {
    std::error_code ec;
    if (!wal_header(path) || fs::exists(path + "-shm", ec)) return false;
    fs::path folder = fs::absolute(path, ec).parent_path();
    if (::access(folder.c_str(), W_OK) == 0) return false;  // SQLite makes the -shm itself
    // No -shm: no connection is open on the file. Commits still in the -wal would be missed.
    if (fs::exists(path + "-wal", ec) && fs::file_size(path + "-wal", ec) > 0)
        throw SQLite::Exception(
            fmt::format("{}: its write-ahead log {}-wal holds commits and its folder cannot be "
                        "written (for the -shm): open it once where it can be written",
                        path, path),
            SQLITE_CANTOPEN);
    return true;
}

std::string read_only_uri(const std::string& path) {
    std::error_code ec;
    const std::string abs = fs::absolute(path, ec).string();
    std::string uri = "file:";
    for (unsigned char c : abs) {
        if (c == '%' || c == '?' || c == '#' || c < 0x20 || c >= 0x7f)
            uri += fmt::format("%{:02X}", c);
        else
            uri += static_cast<char>(c);
    }
    return uri + (read_immutable(path) ? "?mode=ro&immutable=1" : "?mode=ro");
}

std::unique_ptr<SQLite::Database> open_read_only(const std::string& path) {
    auto db = std::make_unique<SQLite::Database>(read_only_uri(path),
                                                 SQLite::OPEN_READONLY | SQLite::OPEN_URI);
    db->setBusyTimeout(10000);
    return db;
}

namespace {
// What a file and its -wal look like (device, inode, sizes, change times): a file found sound
// is not checked again by this process while it looks the same (check, then open to write).
std::string file_state(const std::string& path) {
    std::string out;
    for (const std::string& f : {path, path + "-wal"}) {
        struct stat st {};
        if (::stat(f.c_str(), &st) != 0) {
            out += "-;";
            continue;
        }
        out += fmt::format("{}:{}:{}:{}.{};", st.st_dev, st.st_ino, st.st_size, st.st_mtim.tv_sec,
                           st.st_mtim.tv_nsec);
    }
    return out;
}
std::mutex sound_mutex;
std::set<std::string> sound_files;
}  // namespace

void check_sound(SQLite::Database& db, const std::string& path, const std::string& schema) {
    const std::string state = schema == "main" ? file_state(path) : std::string();
    if (!state.empty()) {
        const std::lock_guard<std::mutex> lock(sound_mutex);
        if (sound_files.count(state)) return;
    }
    std::string problem;
    try {
        SQLite::Statement q(db, fmt::format("PRAGMA {}.quick_check(1)", schema));
        if (q.executeStep()) problem = q.getColumn(0).getString();
    } catch (const SQLite::Exception& e) {
        if ((e.getErrorCode() & 0xff) != SQLITE_CORRUPT) throw;
        problem = e.what();
    }
    if (problem == "ok") {
        if (!state.empty()) {
            const std::lock_guard<std::mutex> lock(sound_mutex);
            sound_files.insert(state);
        }
        return;
    }
    throw SQLite::Exception(
        fmt::format("{}: damaged database (quick_check: {})", path, keys::escaped(problem, 200)),
        SQLITE_CORRUPT);
}

void rethrow_naming(const SQLite::Exception& e, const std::string& path) {
    if ((e.getErrorCode() & 0xff) == SQLITE_NOTADB)
        throw std::runtime_error(fmt::format("{}: {}", path, e.what()));
    const std::string what = e.what();
    if (what.rfind(path + ":", 0) == 0) throw;  // named already: e itself, as it is
    throw SQLite::Exception(fmt::format("{}: {}", path, what), e.getErrorCode());
}

}  // namespace seqalloc
