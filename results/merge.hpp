// results/merge.hpp — combine result databases (e.g. the shards of one campaign).
//
// Campaign runs are identified by (campaign_name, run_key): a run the output already holds
// is skipped, so merging the shards of a campaign gives the database a single-machine run
// of that campaign gives (same runs, same results; row ids differ). Runs stored by
// `seqalloc run` (no campaign key) are skipped when an identical run — same scenario hash,
// seed, robots, policy, options, run number and trace hash — is already there. Campaign rows
// (provenance) are copied once each.
//
//   ResultStore out("all.db");
//   MergeStats s = merge_into(out, "shard0.db");
#pragma once
#include <cstddef>
#include <string>

namespace seqalloc {

class ResultStore;

struct MergeStats {
    std::size_t campaigns_added = 0;
    std::size_t runs_added = 0;
    std::size_t runs_skipped = 0;
};

// Checks that `path` is a seqalloc database of a schema version this build reads (version 1
// files are merged and reported as they are, and migrated when opened for writing); throws
// std::runtime_error naming the file otherwise. Opens it read-only; returns the version.
int check_result_db(const std::string& path);
// check_result_db on a command's input `field` (--db): what it refuses is InputError
// "FIELD PATH: ..." (exit 2); a damaged or unreadable file stays SQLite::Exception (exit 3).
int check_result_input(const std::string& path, const char* field = "--db");

// Copies every run of `in_path` missing from `out`, in one transaction. The caller checks
// `in_path` with check_result_db first (seqalloc merge checks every input before writing).
MergeStats merge_into(ResultStore& out, const std::string& in_path);

}  // namespace seqalloc
