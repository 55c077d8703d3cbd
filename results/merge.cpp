#include "results/merge.hpp"

#include <fmt/format.h>

#include <SQLiteCpp/SQLiteCpp.h>
#include <sqlite3.h>
#include <stdexcept>

#include "core/base/key_table.hpp"
#include "results/campaign_store.hpp"
#include "results/db_files.hpp"
#include "results/result_store.hpp"
#include "seqalloc/input_file.hpp"

namespace seqalloc {

int check_result_db(const std::string& path) {
    // SQLite opens by name: a FIFO would block it forever.
    if (const std::string why = InputFile::problem_of(path); !why.empty())
        throw std::runtime_error(fmt::format("{}: {}", path, why));
    try {
        const auto opened = open_read_only(path);
        SQLite::Database& db = *opened;
        const int version = db.execAndGet("PRAGMA user_version").getInt();
        // Version 3 has views named run, run_param, ... where older versions have tables; every
        // relation a merge, a report or an export reads must be there.
        const int relations =
            db.execAndGet(
                  "SELECT count(DISTINCT name) FROM sqlite_master WHERE name IN ('run', "
                  "'run_param', 'lower_bound', 'scalar', 'campaign') AND type IN ('table', 'view')")
                .getInt();
        if (relations != 5)
            throw std::runtime_error(fmt::format("{}: not a seqalloc results database", path));
        if (version < kOldestSchemaVersion || version > kSchemaVersion)
            throw std::runtime_error(
                fmt::format("{}: schema version {}, this seqalloc reads versions {} to {}{}", path,
                            version, kOldestSchemaVersion, kSchemaVersion,
                            version > kSchemaVersion ? " (written by a newer seqalloc)" : ""));
        check_sound(db, path);
        return version;
    } catch (const SQLite::Exception& e) {
        rethrow_naming(e, path);  // not a database at all: bad input; anything else: exit 3
    }
}

int check_result_input(const std::string& path, const char* field) {
    try {
        return check_result_db(path);
    } catch (const SQLite::Exception&) {
        throw;  // damaged or unreadable: a database error
    } catch (const std::runtime_error& e) {
        throw InputError(fmt::format("{} {}", field, e.what()));
    }
}

namespace {

// Campaign rows of src into main (an identical row is reused), old id -> new id in temp.merge_cmap.
std::size_t map_campaigns(SQLite::Database& db) {
    SQLite::Statement q(
        db,
        "SELECT campaign_id, name, kind, created_at, git_commit, git_dirty, compiler, build_type, "
        "seqalloc_version, command_line, source_text FROM src.campaign ORDER BY campaign_id");
    SQLite::Statement find(
        db,
        "SELECT campaign_id FROM main.campaign WHERE name=? AND kind=? AND created_at=? AND "
        "git_commit=? AND git_dirty=? AND compiler=? AND build_type=? AND seqalloc_version=? "
        "AND command_line=? AND source_text=? LIMIT 1");
    SQLite::Statement ins(
        db,
        "INSERT INTO main.campaign (name, kind, created_at, git_commit, git_dirty, compiler, "
        "build_type, seqalloc_version, command_line, source_text) VALUES (?,?,?,?,?,?,?,?,?,?)");
    SQLite::Statement map(db, "INSERT INTO temp.merge_cmap (old, new) VALUES (?, ?)");
    std::size_t added = 0;
    while (q.executeStep()) {
        for (int i = 1; i <= 10; ++i) {
            if (i == 5) {  // git_dirty is an integer
                find.bind(i, q.getColumn(i).getInt());
                ins.bind(i, q.getColumn(i).getInt());
            } else {
                find.bind(i, q.getColumn(i).getString());
                ins.bind(i, q.getColumn(i).getString());
            }
        }
        std::int64_t id = 0;
        if (find.executeStep()) {
            id = find.getColumn(0).getInt64();
        } else {
            ins.exec();
            id = db.getLastInsertRowid();
            ++added;
        }
        find.reset();
        ins.reset();
        map.bind(1, q.getColumn(0).getInt64());
        map.bind(2, id);
        map.exec();
        map.reset();
    }
    return added;
}

// Which runs of src to copy (temp.merge_pick, new ids = old ids + offset): campaign runs whose
// (campaign, key) main lacks, and other runs main holds no identical copy of.
void pick_runs(SQLite::Database& db, bool src_has_links) {
    const std::int64_t offset =
        db.execAndGet("SELECT COALESCE(MAX(run_id), 0) FROM main.run_data").getInt64();
    const std::string off = std::to_string(offset);
    if (src_has_links) {
        db.exec("INSERT INTO temp.merge_pick (old, new) SELECT l.run_id, l.run_id + " + off +
                " FROM src.campaign_run l WHERE NOT EXISTS (SELECT 1 FROM main.campaign_run_data m "
                "JOIN main.campaign_run_name n ON n.name_id = m.name_id WHERE n.name = "
                "l.campaign_name AND m.run_key = seqalloc_run_key(l.run_key))");
    }
    db.exec("INSERT INTO temp.merge_pick (old, new) SELECT r.run_id, r.run_id + " + off +
            " FROM src.run r WHERE " +
            (src_has_links
                 ? std::string("r.run_id NOT IN (SELECT run_id FROM src.campaign_run) AND ")
                 : "") +
            "NOT EXISTS (SELECT 1 FROM main.run m WHERE m.scenario_hash = r.scenario_hash AND "
            "m.policy = r.policy "
            "AND m.robots = r.robots AND m.seed = r.seed AND m.run_number = r.run_number AND "
            "m.scenario = r.scenario "
            "AND m.policy_config = r.policy_config AND m.trace_hash = r.trace_hash AND m.status = "
            "r.status "
            "AND m.completion_time = r.completion_time)");
}

// The picked runs with their child rows and campaign links. Every source version is read
// through its run, run_param, lower_bound and scalar (tables, or version 3's views): a
// version-1 source has no policy_path ('' as its migration gives) and text run_param values
// (typed on the way). Parameter sets and setups main holds already are shared, not copied.
void copy_picked(SQLite::Database& db, bool src_has_links, int src_version) {
    copy_runs(db,
              RunSource{"src.run", "src.run_param", "src.lower_bound", "src.scalar", src_version},
              "temp.merge_pick", "temp.merge_cmap");
    if (src_has_links)
        insert_campaign_links(
            db,
            "SELECT l.campaign_name, l.run_key, p.new AS run_id, l.run_index, l.experiment FROM "
            "src.campaign_run l JOIN temp.merge_pick p ON p.old = l.run_id");
}
}  // namespace

MergeStats merge_into(ResultStore& out, const std::string& in_path) {
    SQLite::Database& db = out.db();
    MergeStats stats;
    {
        SQLite::Statement att(db, "ATTACH DATABASE ? AS src");
        att.bind(1, read_only_uri(in_path));  // read only, in a folder one cannot write too
        att.exec();
    }
    struct Detach {
        SQLite::Database& d;
        ~Detach() {
            try {
                d.exec("DETACH DATABASE src");
            } catch (...) {
            }
        }
    } detach{db};
    // IMMEDIATE: the write lock at BEGIN, waiting out the busy timeout for another writer (in
    // WAL mode a connection that reads first gets SQLITE_BUSY at once when it comes to write).
    SQLite::Transaction tx(db, SQLite::TransactionBehavior::IMMEDIATE);
    ensure_campaign_schema(db);
    const int src_version = db.execAndGet("PRAGMA src.user_version").getInt();
    const bool src_has_links = has_campaign_links(db, "src");
    db.exec(
        "DROP TABLE IF EXISTS temp.merge_cmap; DROP TABLE IF EXISTS temp.merge_pick;"
        "CREATE TEMP TABLE merge_cmap (old INTEGER PRIMARY KEY, new INTEGER NOT NULL);"
        "CREATE TEMP TABLE merge_pick (old INTEGER PRIMARY KEY, new INTEGER NOT NULL);");
    stats.campaigns_added = map_campaigns(db);
    const std::int64_t total = db.execAndGet("SELECT count(*) FROM src.run").getInt64();
    pick_runs(db, src_has_links);
    copy_picked(db, src_has_links, src_version);
    stats.runs_added =
        static_cast<std::size_t>(db.execAndGet("SELECT count(*) FROM temp.merge_pick").getInt64());
    stats.runs_skipped = static_cast<std::size_t>(total) - stats.runs_added;
    db.exec("DROP TABLE temp.merge_cmap; DROP TABLE temp.merge_pick;");
    tx.commit();
    return stats;
}

}  // namespace seqalloc
