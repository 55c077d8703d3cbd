// app/run_rows.hpp — the stored runs as the report's sections read them: the one table of the
// `run` columns (results/schema.sql: version 2's table, a view over run_data and setup from
// version 3 on; names, types and order as every version has them) and one reader of them, so a
// section names the columns it reads instead of numbering them.
//
//   const RunRowReader rows({&RunRow::run_id, &RunRow::policy, &RunRow::completion_time},
//                           {{"loss", "(SELECT value FROM run_param p WHERE ...)"}});
//   SQLite::Statement q(db, "SELECT " + rows.select("r") + " FROM run r WHERE ...");
//   while (q.executeStep()) {
//       const RunRow run = rows.read(q);              // the columns asked for; the rest stay 0
//       const double loss = rows.extra(q, "loss").getDouble();
//   }
#pragma once
#include <SQLiteCpp/SQLiteCpp.h>
#include <initializer_list>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace seqalloc::cli {

// One row of `run`, its members named as the columns.
struct RunRow {
    long long run_id = 0, campaign_id = 0, run_number = 0, seed = 0;
    std::string scenario, scenario_hash;
    int robots = 0;
    std::string policy, policy_version, policy_sha256, policy_config, status;
    double completion_time = 0, wait_steps = 0;
    long long events = 0, decisions = 0, invalid_actions = 0;
    std::string trace_hash;
    double wall_time = 0;
};

// A column of `run`, by the member it fills.
using RunMember =
    std::variant<long long RunRow::*, int RunRow::*, double RunRow::*, std::string RunRow::*>;

// Every column of `run` in table order: "run_id, campaign_id, ..., wall_time".
std::string run_column_list();
// CREATE TABLE `name` with the columns of `run`, typed as version 2 has them.
std::string run_table_sql(const std::string& name);

class RunRowReader {
public:
    struct Extra {
        std::string name, sql;  // a further column of the SELECT: `sql AS name`
    };
    // Reads `columns` (each once) and then `extras`, in that order. Throws std::logic_error
    // for a column named twice.
    explicit RunRowReader(std::initializer_list<RunMember> columns, std::vector<Extra> extras = {});

    // The columns qualified by `run` (the alias of `run`, or of run_data when `setup` names the
    // alias of setup: a query over the tables of version 3 on), each AS its name, then the
    // extras. Columns and extras stand in the SELECT in this order, which read() knows.
    std::string select(const std::string& run, const std::string& setup = "") const;
    // The same columns without the extras and without AS (a GROUP BY list).
    std::string columns(const std::string& run, const std::string& setup = "") const;

    // The row's columns from a statement whose SELECT list begins with select().
    RunRow read(const SQLite::Statement& q) const;
    // The extra of that name (std::logic_error when there is none).
    SQLite::Column extra(const SQLite::Statement& q, std::string_view name) const;

    // Every row of `q`, each a `Row` (a RunRow with members of its own): the run columns by
    // read(), then more(row) for the rest (from the extras).
    template <class Row, class More>
    std::vector<Row> read_all(SQLite::Statement& q, More&& more) const {
        std::vector<Row> rows;
        while (q.executeStep()) {
            Row row;
            static_cast<RunRow&>(row) = read(q);
            more(row);
            rows.push_back(std::move(row));
        }
        return rows;
    }

private:
    std::vector<std::size_t> columns_;  // indices into the table of `run` columns
    std::vector<Extra> extras_;
    std::string list(const std::string& run, const std::string& setup, bool named) const;
};

}  // namespace seqalloc::cli
