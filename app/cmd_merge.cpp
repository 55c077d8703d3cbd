// seqalloc merge — combine result databases (the shards of a campaign) into one.
#include <fmt/format.h>

#include <SQLiteCpp/Exception.h>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.hpp"
#include "app/no_overwrite.hpp"
#include "app/policy_options.hpp"
#include "results/db_files.hpp"
#include "results/merge.hpp"
#include "results/result_store.hpp"

namespace seqalloc::cli {

namespace {
// Refuses what cannot be merged, reading only: names, missing files, folders, an OUT that is
// an input (or a side file of one), an input that is not a seqalloc database (2) or is damaged (3).
void check_inputs(const std::string& out_path, const std::vector<std::string>& ins) {
    check_db_name(out_path, "OUT.db");
    std::vector<ReadPath> inputs;
    for (const auto& in : ins) {
        const std::string shown = keys::escaped(in);
        std::error_code ec;
        check_db_name(in, "IN.db");
        if (!std::filesystem::exists(in, ec))
            throw InputError(fmt::format("{}: no such file", shown));
        if (std::filesystem::is_directory(in, ec))
            throw InputError(fmt::format("{}: not a file (a folder)", shown));
        inputs.push_back({"IN.db", in, true});
    }
    // OUT and the side files SQLite writes beside it.
    refuse_overwriting_inputs(
        "OUT.db", out_path, {out_path, out_path + "-wal", out_path + "-shm", out_path + "-journal"},
        inputs);
    for (const auto& in : ins) {
        try {
            check_result_db(in);
        } catch (const SQLite::Exception&) {
            throw;  // damaged or unreadable: a database error
        } catch (const std::runtime_error& e) {
            throw InputError(keys::escaped(e.what(), 4096));
        }
    }
}
}  // namespace

int cmd_merge(const std::vector<std::string>& args) {
    po::options_description desc("merge options");
    desc.add_options()("json", "print what was added per input as JSON");
    po::options_description hidden;
    hidden.add_options()("db", po::value<std::vector<std::string>>()->composing(),
                         "OUT.db IN.db...");
    po::positional_options_description pos;
    pos.add("db", -1);
    po::variables_map vm;
    if (parse_or_help(
            args, desc, vm, "seqalloc merge OUT.db IN1.db [IN2.db ...] [--json]",
            "Copies into OUT.db (created when missing) every run of the inputs that it does not "
            "hold.\n"
            "A campaign run is identified by its campaign name and run key, so merging the shard\n"
            "databases of `seqalloc campaign --shard i/N` gives the database of a single-machine "
            "run\n"
            "(same runs, same results), and merging a database twice adds nothing. Every input is\n"
            "checked before OUT.db is opened; the copy of each input is one transaction.",
            &hidden, &pos))
        return kExitOk;
    const bool json = vm.count("json") != 0;
    const std::vector<std::string> files =
        vm.count("db") ? vm["db"].as<std::vector<std::string>>() : std::vector<std::string>{};
    if (files.size() < 2)
        throw InputError("OUT.db IN.db...: need an output and at least one input database");
    const std::string out_path = files[0];
    std::vector<std::string> ins(files.begin() + 1, files.end());
    check_inputs(out_path, ins);  // every input before writing anything
    check_store_target(out_path, "OUT.db");
    // A merge that fails leaves no OUT it created (nor its side files).
    std::error_code ec;
    const bool existed = std::filesystem::exists(out_path, ec);
    struct RemoveNew {
        const std::string& path;
        bool keep;
        ~RemoveNew() {
            if (keep) return;
            std::error_code e;
            for (const char* side : {"", "-wal", "-shm", "-journal"})
                std::filesystem::remove(path + side, e);
        }
    } remove_new{out_path, existed};
    auto out = open_store(out_path, "OUT.db");
    nlohmann::json per_input = nlohmann::json::array();
    std::size_t added = 0, skipped = 0;
    for (const auto& in : ins) {
        const MergeStats s = merge_into(*out, in);
        added += s.runs_added;
        skipped += s.runs_skipped;
        per_input.push_back({{"db", in},
                             {"runs_added", s.runs_added},
                             {"runs_skipped", s.runs_skipped},
                             {"campaigns_added", s.campaigns_added}});
        if (!json)
            std::cout << fmt::format("{}: {} runs added, {} already there\n", in, s.runs_added,
                                     s.runs_skipped);
    }
    out.reset();
    remove_new.keep = true;
    if (json)
        print_json(nlohmann::json{{"out", out_path},
                                  {"runs_added", added},
                                  {"runs_skipped", skipped},
                                  {"inputs", per_input}});
    else
        std::cout << fmt::format("{}: {} runs added in all\n", out_path, added);
    return kExitOk;
}

}  // namespace seqalloc::cli
