// results/wide_table.hpp — every run of a results database as one wide row: the run columns,
// every parameter, every scalar and every lower bound as a column of its own. What
// `seqalloc export` writes (CSV, JSON lines) and `seqalloc.read_results` gives pandas.
//
//   WideQuery q{.campaign = "paper"};
//   for_each_wide_row(path, q, [&](const WideColumns& cols) {...}, [&](const WideRow& row) {...});
//
// Columns, in order: run_id, campaign (the campaign row's name), campaign_id, run_number, seed,
// scenario, scenario_hash, robots, policy, policy_version, policy_sha256, policy_config,
// policy_path, status, completion_time, wait_steps, events, decisions, invalid_actions,
// trace_hash, wall_time; then the parameters (run_param, by name; robots, seed and name are the
// run columns robots, seed and scenario), the scalars (scalar, by name) and the lower bounds
// (bound_<name>), each group sorted by name. A value keeps its SQLite type (integer, real, text);
// NULL where a run has no such row. Rows by run_id. Any schema version seqalloc reads.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <variant>
#include <vector>

namespace seqalloc {

using WideValue = std::variant<std::monostate, std::int64_t, double, std::string>;
using WideRow = std::vector<WideValue>;
using WideColumns = std::vector<std::string>;

struct WideQuery {
    std::string campaign;  // the runs of this campaign (campaign file name or campaign row name)
    std::string where;     // an SQL condition over the wide columns ("" = every run)
    // Asked now and then while SQLite works; true stops the query (InputError "interrupted"):
    // Ctrl-C in Python, where the interpreter only sees the signal between calls.
    std::function<bool()> interrupted;
};

// Reads `path` read-only. Throws InputError for a missing file, a database that is not a
// seqalloc one, an unknown campaign, or a `where` that does not compile (its SQLite message).
void for_each_wide_row(const std::string& path, const WideQuery& query,
                       const std::function<void(const WideColumns&)>& columns,
                       const std::function<void(const WideRow&)>& row);

}  // namespace seqalloc
