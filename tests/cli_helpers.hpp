// tests/cli_helpers.hpp — helpers of the tests that run the seqalloc executable.
#pragma once
#include <SQLiteCpp/SQLiteCpp.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace seqalloc::test {

// The seqalloc executable of this build (ctest sets SEQALLOC_BUILD_DIR).
inline std::string seqalloc_exe() {
    const char* b = std::getenv("SEQALLOC_BUILD_DIR");
    return std::string(b ? b : SEQALLOC_TEST_BUILD_DIR) + "/seqalloc";
}

// An empty folder <temp>/<name>_<pid>, created afresh.
inline std::filesystem::path fresh_temp_dir(const std::string& name) {
    const std::filesystem::path d =
        std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
}

// The single integer a query returns (e.g. SELECT count(*) ...).
inline long long sql_scalar(const std::filesystem::path& db, const std::string& sql) {
    SQLite::Database d(db.string(), SQLite::OPEN_READONLY);
    return d.execAndGet(sql).getInt64();
}

}  // namespace seqalloc::test
