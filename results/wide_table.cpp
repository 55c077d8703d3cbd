#include "results/wide_table.hpp"

#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <sqlite3.h>
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>

#include "events/key_table.hpp"
#include "results/merge.hpp"

namespace seqalloc {

namespace {

constexpr const char* kRunColumns[] = {
    "run_id",        "campaign",      "campaign_id", "run_number",      "seed",
    "scenario",      "scenario_hash", "robots",      "policy",          "policy_version",
    "policy_sha256", "policy_config", "policy_path", "status",          "completion_time",
    "wait_steps",    "events",        "decisions",   "invalid_actions", "trace_hash",
    "wall_time"};

std::string quoted_id(const std::string& name) {
    std::string out = "\"";
    for (char c : name) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
}

std::string quoted_text(const std::string& text) {
    std::string out = "'";
    for (char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
    return out + "'";
}

std::vector<std::string> distinct_names(SQLite::Database& db, const char* sql) {
    std::vector<std::string> names;
    SQLite::Statement q(db, sql);
    while (q.executeStep()) names.push_back(q.getColumn(0).getString());
    std::sort(names.begin(), names.end());
    return names;
}

// The SELECT of the wide table over the views every schema version has (run, run_param,
// scalar, lower_bound) and the campaign table.
std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string wide_select(SQLite::Database& db, WideColumns& columns) {
    std::set<std::string> has;  // the run view's columns (version 1 has no policy_path)
    {
        SQLite::Statement info(db, "PRAGMA table_info(run)");
        while (info.executeStep()) has.insert(info.getColumn(1).getString());
    }
    std::string sql = "SELECT r.run_id AS run_id, c.name AS campaign, r.campaign_id AS campaign_id";
    for (const char* col : kRunColumns) {
        columns.emplace_back(col);
        const std::string c(col);
        if (c == "run_id" || c == "campaign" || c == "campaign_id") continue;
        sql += has.count(c) ? ", r." + c : ", '' AS " + c;
    }
    std::set<std::string> used;  // SQLite's names ignore case: so do the clashes
    for (const auto& c : columns) used.insert(lower(c));
    auto add = [&](const std::string& name, const std::string& expr) {
        std::string col = name;
        while (!used.insert(lower(col)).second) col = "_" + col;  // never two columns of one name
        columns.push_back(col);
        sql += fmt::format(", ({}) AS {}", expr, quoted_id(col));
    };
    for (const auto& p : distinct_names(db, "SELECT DISTINCT name FROM run_param"))
        if (lower(p) != "robots" && lower(p) != "seed" && lower(p) != "name")
            add(p, fmt::format("SELECT value FROM run_param WHERE run_id = r.run_id AND name = {}",
                               quoted_text(p)));
    for (const auto& s : distinct_names(db, "SELECT DISTINCT name FROM scalar"))
        add(s, fmt::format("SELECT value FROM scalar WHERE run_id = r.run_id AND name = {}",
                           quoted_text(s)));
    for (const auto& b : distinct_names(db, "SELECT DISTINCT name FROM lower_bound"))
        add("bound_" + b,
            fmt::format("SELECT value FROM lower_bound WHERE run_id = r.run_id AND name = {}",
                        quoted_text(b)));
    return sql + " FROM run r LEFT JOIN campaign c ON c.campaign_id = r.campaign_id";
}

std::string campaign_filter(SQLite::Database& db, const std::string& campaign) {
    const bool links =
        db.execAndGet("SELECT count(*) FROM sqlite_master WHERE name = 'campaign_run'").getInt() >
        0;
    std::string cond = fmt::format(
        "campaign_id IN (SELECT campaign_id FROM campaign WHERE name = {})", quoted_text(campaign));
    if (links)
        cond +=
            fmt::format(" OR run_id IN (SELECT run_id FROM campaign_run WHERE campaign_name = {})",
                        quoted_text(campaign));
    return "(" + cond + ")";
}

WideValue value_of(const SQLite::Column& c) {
    if (c.isInteger()) return static_cast<std::int64_t>(c.getInt64());
    if (c.isFloat()) return c.getDouble();
    if (c.isNull()) return std::monostate{};
    return c.getString();
}

}  // namespace

void for_each_wide_row(const std::string& path, const WideQuery& query,
                       const std::function<void(const WideColumns&)>& columns,
                       const std::function<void(const WideRow&)>& row) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        throw InputError(fmt::format("--db {}: not a file (a folder)", keys::escaped(path)));
    if (!std::filesystem::exists(path, ec))
        throw InputError(fmt::format("--db {}: no such file", keys::escaped(path)));
    if (!std::filesystem::is_regular_file(path, ec))
        throw InputError(fmt::format("--db {}: not a regular file", keys::escaped(path)));
    try {
        check_result_db(path);
    } catch (const std::runtime_error& e) {
        throw InputError(fmt::format("--db {}", e.what()));
    }
    SQLite::Database db(path, SQLite::OPEN_READONLY);
    const auto* stop = &query.interrupted;
    if (query.interrupted)
        sqlite3_progress_handler(
            db.getHandle(), 100000,
            [](void* f) { return (*static_cast<const std::function<bool()>*>(f))() ? 1 : 0; },
            const_cast<std::function<bool()>*>(stop));
    WideColumns cols;
    std::string sql = "SELECT * FROM (" + wide_select(db, cols) + ") WHERE 1";
    SQLite::Statement check(db, sql + " LIMIT 0");  // the table itself compiles (else: a bug)
    if (!query.campaign.empty()) {
        sql += " AND " + campaign_filter(db, query.campaign);
        if (db.execAndGet("SELECT count(*) FROM (" + sql + ")").getInt() == 0)
            throw InputError(fmt::format("--campaign {}: no runs of that campaign in {}",
                                         keys::escaped(query.campaign), keys::escaped(path)));
    }
    if (!query.where.empty()) {
        if (query.where.find(';') != std::string::npos)
            throw InputError("where: one SQL condition, without ';'");
        sql += " AND (" + query.where + ")";
    }
    sql += " ORDER BY run_id";
    std::unique_ptr<SQLite::Statement> q;
    try {
        q = std::make_unique<SQLite::Statement>(db, sql);
    } catch (const SQLite::Exception& e) {
        throw InputError(fmt::format("where {}: {}", keys::escaped(query.where), e.what()));
    }
    columns(cols);
    WideRow values(cols.size());
    try {
        while (q->executeStep()) {
            for (int i = 0; i < q->getColumnCount(); ++i)
                values[static_cast<std::size_t>(i)] = value_of(q->getColumn(i));
            row(values);
        }
    } catch (const SQLite::Exception& e) {
        if (e.getErrorCode() == SQLITE_INTERRUPT) throw InputError("read_results: interrupted");
        throw;
    }
}

}  // namespace seqalloc
