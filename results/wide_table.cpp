#include "results/wide_table.hpp"

#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <sqlite3.h>
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>

#include "core/base/key_table.hpp"
#include "results/db_files.hpp"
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

// A --where must stay one expression inside its parentheses: no comment (that could end the
// statement's text early), no ';', parentheses balanced outside quotes ("1) OR (1" would change
// the query's shape). Throws InputError naming what is wrong.
void check_filter_text(const std::string& where) {
    int depth = 0;
    for (std::size_t i = 0; i < where.size(); ++i) {
        const char c = where[i];
        if (c == '\'' || c == '"' || c == '`' || c == '[') {
            const char close = c == '[' ? ']' : c;
            const std::size_t end = where.find(close, i + 1);
            if (end == std::string::npos) break;  // unterminated: SQLite's own error
            i = end;
        } else if (c == ';') {
            throw InputError("where: one SQL condition, without ';'");
        } else if ((c == '-' && i + 1 < where.size() && where[i + 1] == '-') ||
                   (c == '/' && i + 1 < where.size() && where[i + 1] == '*')) {
            throw InputError("where: one SQL condition, without comments (-- or /*)");
        } else if (c == '(' || c == ')') {
            depth += c == '(' ? 1 : -1;
            if (depth < 0) throw InputError("where: a ')' without its '(' (one SQL condition)");
        }
    }
    if (depth != 0) throw InputError("where: a '(' without its ')' (one SQL condition)");
}

// Functions a filter may call: SQLite's pure built-ins (no load_extension, no file access).
bool pure_function(const char* name) {
    static const std::set<std::string> kPure = {
        "abs",      "char",       "coalesce", "date",  "datetime",  "format",  "glob",
        "hex",      "ifnull",     "iif",      "instr", "julianday", "length",  "like",
        "likely",   "likelihood", "lower",    "ltrim", "max",       "min",     "nullif",
        "printf",   "quote",      "replace",  "round", "rtrim",     "sign",    "strftime",
        "substr",   "substring",  "time",     "trim",  "typeof",    "unicode", "unixepoch",
        "unlikely", "upper",      "acos",     "asin",  "atan",      "atan2",   "ceil",
        "ceiling",  "cos",        "exp",      "floor", "ln",        "log",     "log10",
        "log2",     "mod",        "pi",       "pow",   "power",     "sin",     "sqrt",
        "tan",      "trunc",      "count",    "sum",   "total",     "avg",     "group_concat"};
    return name && kPure.count(lower(name)) > 0;
}

// The authorizer while the filtered query is compiled: reading and pure functions only, so a
// filter cannot load an extension, attach a file or write.
struct FilterGuard {
    std::string denied;  // what was refused, for the message
    static int check(void* self, int action, const char* a, const char* b, const char*,
                     const char*) {
        auto* g = static_cast<FilterGuard*>(self);
        switch (action) {
            case SQLITE_SELECT:
            case SQLITE_READ:
            case SQLITE_RECURSIVE:  // reads only; a runaway one is interrupted (Ctrl-C)
                return SQLITE_OK;
            case SQLITE_FUNCTION:
                if (pure_function(b)) return SQLITE_OK;
                g->denied = fmt::format("the function {}() is not allowed", b ? b : "?");
                return SQLITE_DENY;
            default:
                g->denied = fmt::format("only reading is allowed (action {}{}{})", action,
                                        a ? " " : "", a ? a : "");
                return SQLITE_DENY;
        }
    }
};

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
    check_db_name(path, "--db");
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        throw InputError(fmt::format("--db {}: not a file (a folder)", keys::escaped(path)));
    if (!std::filesystem::exists(path, ec))
        throw InputError(fmt::format("--db {}: no such file", keys::escaped(path)));
    if (!std::filesystem::is_regular_file(path, ec))
        throw InputError(fmt::format("--db {}: not a regular file", keys::escaped(path)));
    check_result_input(path);
    const auto opened = open_read_only(path);
    SQLite::Database& db = *opened;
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
        check_filter_text(query.where);
        sql += " AND (" + query.where + ")";
    }
    sql += " ORDER BY run_id";
    std::unique_ptr<SQLite::Statement> q;
    FilterGuard guard;
    if (!query.where.empty()) sqlite3_set_authorizer(db.getHandle(), &FilterGuard::check, &guard);
    try {
        q = std::make_unique<SQLite::Statement>(db, sql);
    } catch (const SQLite::Exception& e) {
        sqlite3_set_authorizer(db.getHandle(), nullptr, nullptr);
        throw InputError(fmt::format("where {}: {}", keys::escaped(query.where),
                                     guard.denied.empty() ? e.what() : guard.denied));
    }
    sqlite3_set_authorizer(db.getHandle(), nullptr, nullptr);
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
