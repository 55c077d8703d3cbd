#include "results/store_target.hpp"

#include <SQLiteCpp/SQLiteCpp.h>
#include <fmt/format.h>
#include <sqlite3.h>

#include <filesystem>

#include "core/base/key_table.hpp"
#include "results/db_files.hpp"
#include "results/merge.hpp"
#include "results/result_store.hpp"

namespace seqalloc {

void require_folder_of(const std::string& path, const char* field) {
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    std::error_code ec;
    if (parent.empty() || std::filesystem::is_directory(parent, ec)) return;
    const std::string folder = keys::escaped(parent.string());
    if (std::filesystem::exists(parent, ec))
        throw InputError(
            fmt::format("{} {}: {} is not a folder", field, keys::escaped(path), folder));
    throw InputError(
        fmt::format("{} {}: the folder {} does not exist", field, keys::escaped(path), folder));
}

void check_store_target(const std::string& path, const char* field) {
    check_db_name(path, field);
    const std::string shown = keys::escaped(path);
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        require_folder_of(path, field);
        return;
    }
    if (!std::filesystem::is_regular_file(path, ec))
        throw InputError(fmt::format("{} {}: not a regular file", field, shown));
    if (std::filesystem::file_size(path, ec) == 0) return;  // an empty file is an empty database
    try {
        {
            // A database with no tables yet (another process may be creating it) is empty too.
            const auto db = open_read_only(path);
            if (db->execAndGet("SELECT count(*) FROM sqlite_master").getInt() == 0) return;
        }
        check_result_db(path);
    } catch (const SQLite::Exception& e) {
        // Not a database: bad input. Damaged, unreadable, locked past the busy timeout: a
        // database error (exit 3).
        if ((e.getErrorCode() & 0xff) == SQLITE_NOTADB)
            throw InputError(fmt::format("{} {}: {}", field, shown, e.what()));
        const std::string what = e.what();
        if (what.rfind(path + ":", 0) == 0) throw;
        throw SQLite::Exception(fmt::format("{}: {}", path, what), e.getErrorCode());
    } catch (const std::runtime_error& e) {
        // check_result_db names the file itself; SQLite's own errors do not.
        const std::string what = e.what();
        if (what.rfind(path + ":", 0) == 0)
            throw InputError(fmt::format("{} {}", field, keys::escaped(what, 4096)));
        throw InputError(fmt::format("{} {}: {}", field, shown, what));
    }
}

std::unique_ptr<ResultStore> open_store(const std::string& path, const char* field) {
    // The folder is not created: a mistyped folder would hide the results in a new tree.
    check_db_name(path, field);
    require_folder_of(path, field);
    try {
        return std::make_unique<ResultStore>(path);
    } catch (const SQLite::Exception&) {
        // Read-only, damaged, locked past the busy timeout: a database error (exit 3).
        throw;
    } catch (const std::exception& e) {
        throw InputError(
            fmt::format("{} {}: cannot open: {}", field, keys::escaped(path), e.what()));
    }
}

}  // namespace seqalloc
