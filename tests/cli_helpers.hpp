// tests/cli_helpers.hpp — helpers of the tests that run the seqalloc executable.
#pragma once
#include <SQLiteCpp/SQLiteCpp.h>
#include <unistd.h>

#include <cstdint>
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

// Schema 3 keeps what runs share in one `setup` row, behind the view `run`, which cannot be
// updated: gives the runs of run_data matching `where` a copy of their setup with `column` set
// to `value` (what UPDATE run SET column = value WHERE ... did in version 2). Returns the runs
// changed.
inline int set_run_column(SQLite::Database& d, const std::string& column, const std::string& value,
                          const std::string& where) {
    std::string cols, picked;
    for (const char* c : {"scenario_hash", "scenario", "seed", "robots", "policy", "policy_version",
                          "policy_sha256", "policy_config", "policy_path", "param_set_id",
                          "bound_ideal", "bound_greedy", "bound_dqn"}) {
        const char* sep = cols.empty() ? "" : ", ";
        cols.append(sep).append(c);
        picked.append(sep).append(column == c ? "?" : c);
    }
    std::string first = "(SELECT setup_id FROM run_data WHERE ";
    first.append(where).append(" LIMIT 1)");
    std::string same = "SELECT setup_id FROM setup WHERE setup_id = ";
    same.append(first).append(" AND ").append(column).append(" = ?");
    SQLite::Statement q(d, same);
    q.bind(1, value);
    std::int64_t id = 0;
    if (q.executeStep()) {
        id = q.getColumn(0).getInt64();  // the first run's setup has that value already
    } else {
        std::string sql = "INSERT INTO setup (";
        sql.append(cols).append(") SELECT ").append(picked);
        sql.append(" FROM setup WHERE setup_id = ").append(first);
        SQLite::Statement ins(d, sql);
        ins.bind(1, value);
        if (ins.exec() != 1) return -1;
        id = d.getLastInsertRowid();
    }
    std::string update = "UPDATE run_data SET setup_id = ";
    update.append(std::to_string(id)).append(" WHERE ").append(where);
    return d.exec(update);
}

}  // namespace seqalloc::test
