// app/slurm_script.hpp — `seqalloc campaign FILE --slurm-array N`: ready Slurm batch scripts.
//
//   seqalloc campaign scenarios/paper.ini --db results/paper.db --slurm-array 16 --cpus 4
//   results/paper.slurm/submit.sh      # the array of 16 shards, then the merge after them
//
// Writes into one folder: array.sbatch (shard SLURM_ARRAY_TASK_ID of N, each into
// shards/shard.I.db), merge.sbatch (merges the N shards into --db), submit.sh (submits the
// array, then the merge with --dependency=afterok on it) and mpi.sbatch (the same campaign as
// one MPI job of N tasks, srun --mpi=pmix). Every path is absolute and every value is quoted
// for the shell: data never reaches a shell unescaped.
#pragma once
#include <string>

#include "app/cli.hpp"

namespace seqalloc::cli {

// --slurm-array N, --partition P, --cpus C, --time T, --slurm-out DIR.
void add_slurm_options(po::options_description& desc);

// True when any of them was given (the others then need --slurm-array).
bool slurm_requested(const po::variables_map& vm);

// Checks the options and the campaign file (as a run would), then writes the scripts and
// prints what to submit. `threads_default` is --cpus's default. Throws InputError before
// writing anything.
// `own_db`: db is the campaign's default database, whose folder is made when missing.
int write_slurm_scripts(const po::variables_map& vm, const std::string& file, const std::string& db,
                        int threads_default, bool own_db = false);

// `s` as one word for a POSIX shell: in single quotes, each ' written as '\''.
std::string shell_quote(const std::string& s);

}  // namespace seqalloc::cli
