// seqalloc campaign --slurm-array N — writes the Slurm batch scripts of a sharded campaign.
#include "app/slurm_script.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <string_view>

#include "app/campaign_exec.hpp"
#include "app/no_overwrite.hpp"
#include "app/policy_options.hpp"
#include "core/base/key_table.hpp"
#include "core/config/scenario_io.hpp"

namespace seqalloc::cli {

namespace fs = std::filesystem;

namespace {

struct SlurmPlan {
    int shards = 1;
    int cpus = 1;
    std::string partition, time;  // "" = the cluster's default
    fs::path dir, exe, file, db;  // absolute
    std::string job;              // the job name: the campaign's name
};

// The #SBATCH lines every script shares. Values are checked words: sbatch reads these lines
// itself, without a shell.
std::string directives(const SlurmPlan& p, const std::string& job, int cpus) {
    std::string s = fmt::format("#SBATCH --job-name={}\n#SBATCH --cpus-per-task={}\n", job, cpus);
    if (!p.partition.empty()) s += fmt::format("#SBATCH --partition={}\n", p.partition);
    if (!p.time.empty()) s += fmt::format("#SBATCH --time={}\n", p.time);
    return s;
}

std::string header(const std::string& what) {
    return "#!/bin/bash\n# " + what +
           "\n# Written by seqalloc campaign --slurm-array (docs/campaigns.md, \"Many "
           "machines\").\n";
}

std::string array_script(const SlurmPlan& p) {
    return header(
               fmt::format("One shard of the campaign per array task ({} shards). A failed task is "
                           "resubmitted alone\n# (sbatch --array=5 array.sbatch) and resumes.",
                           p.shards)) +
           fmt::format("#SBATCH --array=0-{}\n", p.shards - 1) + directives(p, p.job, p.cpus) +
           fmt::format(
               "set -euo pipefail\n"
               "seqalloc={}\n"
               "campaign={}\n"
               "shards={}\n"
               "task=${{SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch}}\n"
               "mkdir -p -- \"$shards\"\n"
               "exec \"$seqalloc\" campaign \"$campaign\" --shard \"$task/{}\" \\\n"
               "    --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\" --db \"$shards/shard.$task.db\" "
               "-q\n",
               shell_quote(p.exe.string()), shell_quote(p.file.string()),
               shell_quote((p.dir / "shards").string()), p.shards, p.cpus);
}

std::string merge_script(const SlurmPlan& p) {
    return header(
               "Merges the shards of array.sbatch into one database (submit.sh runs it after "
               "them).") +
           directives(p, p.job + "-merge", 1) +
           fmt::format(
               "set -euo pipefail\n"
               "seqalloc={}\n"
               "shards={}\n"
               "db={}\n"
               "inputs=()\n"
               "for ((i = 0; i < {}; i++)); do inputs+=(\"$shards/shard.$i.db\"); done\n"
               "exec \"$seqalloc\" merge \"$db\" \"${{inputs[@]}}\"\n",
               shell_quote(p.exe.string()), shell_quote((p.dir / "shards").string()),
               shell_quote(p.db.string()), p.shards);
}

std::string submit_script(const SlurmPlan& p) {
    return header("Submits array.sbatch, then merge.sbatch to start once every task succeeded.") +
           fmt::format(
               "set -euo pipefail\n"
               "here={}\n"
               "mkdir -p -- \"$here/logs\"\n"
               "array=$(sbatch --parsable --output=\"$here/logs/%x_%A_%a.out\" "
               "\"$here/array.sbatch\")\n"
               "array=${{array%%;*}}  # jobid;cluster on a multi-cluster setup\n"
               "merge=$(sbatch --parsable --dependency=\"afterok:$array\" "
               "--output=\"$here/logs/%x_%j.out\" \"$here/merge.sbatch\")\n"
               "merge=${{merge%%;*}}\n"
               "echo \"array job $array ({} tasks), then merge job $merge into \"{}\n",
               shell_quote(p.dir.string()), p.shards, shell_quote(p.db.string()));
}

std::string mpi_script(const SlurmPlan& p) {
    return header(fmt::format(
               "The same campaign as one MPI job of {} tasks: rank 0 writes the database (it "
               "waits\n# without spinning), the others simulate. Submit: sbatch mpi.sbatch",
               p.shards)) +
           fmt::format("#SBATCH --ntasks={}\n", p.shards) + directives(p, p.job + "-mpi", p.cpus) +
           fmt::format(
               "set -euo pipefail\n"
               "seqalloc={}\n"
               "campaign={}\n"
               "db={}\n"
               "# Debian's slurm-wlm and OpenMPI meet through PMIx (srun --mpi=list names it).\n"
               "exec srun --mpi=pmix \"$seqalloc\" campaign \"$campaign\" --mpi \\\n"
               "    --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\" --db \"$db\" -q\n",
               shell_quote(p.exe.string()), shell_quote(p.file.string()),
               shell_quote(p.db.string()), p.cpus);
}

// Text of 1..max characters, each an ASCII letter or digit or one of `extra`.
bool word_of(std::string_view v, std::string_view extra, std::size_t max) {
    const auto ok = [extra](char c) {
        return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
               extra.find(c) != std::string_view::npos;
    };
    return !v.empty() && v.size() <= max && std::all_of(v.begin(), v.end(), ok);
}

// lo..hi ASCII digits.
bool digits(std::string_view v, std::size_t lo, std::size_t hi) {
    return v.size() >= lo && v.size() <= hi &&
           std::all_of(v.begin(), v.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// A Slurm time limit: ([0-9]{1,4}-)?[0-9]{1,6}(:[0-9]{1,2}){0,2}.
bool slurm_time(std::string_view v) {
    if (const auto dash = v.find('-'); dash != std::string_view::npos) {
        if (!digits(v.substr(0, dash), 1, 4)) return false;
        v.remove_prefix(dash + 1);
    }
    std::size_t part = 0;
    while (true) {
        const auto colon = v.find(':');
        if (!digits(v.substr(0, colon), 1, part == 0 ? 6 : 2)) return false;
        if (colon == std::string_view::npos) return true;
        if (++part > 2) return false;
        v.remove_prefix(colon + 1);
    }
}

std::string checked(const po::variables_map& vm, const char* key, bool (*valid)(std::string_view),
                    const char* allowed) {
    if (!vm.count(key)) return "";
    const std::string v = vm[key].as<std::string>();
    if (!valid(v)) throw InputError(fmt::format("--{} {}: {}", key, keys::escaped(v), allowed));
    return v;
}

// Every option checked, nothing written.
SlurmPlan plan_of(const po::variables_map& vm, const std::string& file, const std::string& db,
                  int threads_default, bool own_db) {
    for (const char* other : {"mpi", "dry-run"})
        if (vm.count(other))
            throw InputError(
                fmt::format("--{}: not with --slurm-array (the scripts run the "
                            "campaign; mpi.sbatch is the MPI variant)",
                            other));
    if (!vm["shard"].defaulted())
        throw InputError("--shard: not with --slurm-array (array task i runs shard i/N)");
    for (const char* key : {"partition", "cpus", "time", "slurm-out"})
        if (vm.count(key) && !vm.count("slurm-array"))
            throw InputError(fmt::format("--{}: only with --slurm-array N", key));
    SlurmPlan p;
    p.shards = static_cast<int>(
        parse_integer("slurm-array", vm["slurm-array"].as<std::string>(), 1, 1000));
    p.cpus = vm.count("cpus")
                 ? static_cast<int>(parse_integer("cpus", vm["cpus"].as<std::string>(), 1, 256))
                 : threads_default;
    p.partition = checked(
        vm, "partition", [](std::string_view v) { return word_of(v, "_.,-", 128); },
        "a partition name or list: letters, digits and _ . , - only");
    p.time = checked(vm, "time", slurm_time,
                     "a Slurm time limit: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS");
    std::error_code ec;
    // The campaign's own database (no --db): its folder is made when the scripts are written.
    const bool make_folder = own_db && !fs::is_directory(fs::path(db).parent_path(), ec);
    if (!make_folder) check_store_target(db);
    const std::string out = vm.count("slurm-out")
                                ? vm["slurm-out"].as<std::string>()
                                : fs::path(db).replace_extension(".slurm").string();
    // Slurm expands % in output paths (logs/%x_%A_%a.out).
    if (out.empty() || out.find('%') != std::string::npos)
        throw InputError(fmt::format("--slurm-out {}: a folder name without % (Slurm expands it)",
                                     keys::escaped(out)));
    if (fs::exists(out, ec) && !fs::is_directory(out, ec))
        throw InputError(fmt::format("--slurm-out {}: not a folder", keys::escaped(out)));
    if (!fs::is_directory(out, ec) && !(make_folder && !vm.count("slurm-out")))
        require_folder_of(out, "--slurm-out");
    p.dir = fs::absolute(out).lexically_normal();
    p.db = fs::absolute(db).lexically_normal();
    p.file = fs::absolute(file).lexically_normal();
    p.exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) throw std::runtime_error("cannot find the seqalloc executable: " + ec.message());
    // As a dry run would: a bad file or a missing plugin fails here, not in 16 cluster jobs;
    // no policy is started (no policy code runs: writing scripts runs nothing).
    const PreparedCampaign prep = prepare_campaign(file, Shard{}, false);
    // The scripts never go over what the campaign reads: its file, the database, its plugins
    // and the files its policies' options name.
    std::vector<ReadPath> inputs = {{"campaign file", file}, {"--db", db, true}};
    std::set<std::string> seen;
    for (const CampaignPoint& pt : prep.campaign.points) {
        if (seen.insert(pt.policy_resolved).second)
            inputs.push_back({"policy", pt.policy_resolved});
        for (const auto& [k, v] : pt.policy_options_resolved)
            if (!v.empty() && seen.insert(v).second && fs::exists(v, ec))
                inputs.push_back({"policy option " + k, v});
    }
    refuse_folder_over_inputs(
        "--slurm-out", out,
        [](const std::string& name) {
            return name == "array.sbatch" || name == "merge.sbatch" || name == "submit.sh" ||
                   name == "mpi.sbatch";
        },
        inputs);
    const std::string& name = prep.campaign.name;
    p.job = word_of(name, "_.-", 64) ? name : "seqalloc";
    return p;
}

void write_text(const fs::path& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << text;
    f.close();
    if (!f) throw std::runtime_error("cannot write " + path.string());
    fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add);
}

}  // namespace

void add_slurm_options(po::options_description& desc) {
    // clang-format off
    desc.add_options()
        ("slurm-array", po::value<std::string>(),
         "write Slurm scripts for N shards (array, merge, submit, MPI variant) and run nothing")
        ("partition", po::value<std::string>(), "with --slurm-array: the Slurm partition")
        ("cpus", po::value<std::string>(),
         "with --slurm-array: CPUs per task and --threads (default: --threads, or all cores)")
        ("time", po::value<std::string>(), "with --slurm-array: the time limit (HH:MM:SS, ...)")
        ("slurm-out", po::value<std::string>(),
         "with --slurm-array: the scripts' folder (default: --db with .slurm for .db)");
    // clang-format on
}

bool slurm_requested(const po::variables_map& vm) {
    for (const char* key : {"slurm-array", "partition", "cpus", "time", "slurm-out"})
        if (vm.count(key)) return true;
    return false;
}

std::string shell_quote(const std::string& s) {
    std::string q = "'";
    for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

int write_slurm_scripts(const po::variables_map& vm, const std::string& file, const std::string& db,
                        int threads_default, bool own_db) {
    const SlurmPlan p = plan_of(vm, file, db, threads_default, own_db);
    if (own_db) fs::create_directories(p.db.parent_path());
    fs::create_directory(p.dir);
    write_text(p.dir / "array.sbatch", array_script(p));
    write_text(p.dir / "merge.sbatch", merge_script(p));
    write_text(p.dir / "submit.sh", submit_script(p));
    write_text(p.dir / "mpi.sbatch", mpi_script(p));
    if (vm.count("json")) {
        print_json(nlohmann::json{{"slurm_dir", p.dir.string()},
                                  {"shards", p.shards},
                                  {"cpus_per_task", p.cpus},
                                  {"db", p.db.string()}});
        return kExitOk;
    }
    std::cout << fmt::format(
        "wrote {0}/array.sbatch ({1} shards, {2} CPUs each), merge.sbatch, submit.sh, "
        "mpi.sbatch\nsubmit: {0}/submit.sh   (the merge into {3} follows the array)\n"
        "or as one MPI job: sbatch {0}/mpi.sbatch\n",
        shell_quote(p.dir.string()), p.shards, p.cpus, shell_quote(p.db.string()));
    return kExitOk;
}

}  // namespace seqalloc::cli
