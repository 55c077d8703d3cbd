// seqalloc report — the figures of the paper (Figs. 9–13) from a results database, with gnuplot.
//
// For every figure DIR gets NAME.dat (the numbers), NAME.gp (the gnuplot script), NAME.svg and
// NAME.png, and DIR/report.md a table of every figure's numbers with the paper's printed values
// beside ours where the paper gives them (app/report.hpp holds the figure table).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cstring>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.hpp"
#include "app/gnuplot.hpp"
#include "app/no_overwrite.hpp"
#include "app/report.hpp"
#include "core/config/scenario.hpp"
#include "seqalloc/input_file.hpp"

namespace seqalloc::cli {

namespace fs = std::filesystem;

namespace {
// What report writes in DIR: report.md, NAME.dat, .gp, .gp.log, .svg and .png.
bool report_writes(const std::string& name) {
    for (const char* ext : {".dat", ".gp", ".log", ".svg", ".png"})
        if (name.size() > std::strlen(ext) &&
            name.compare(name.size() - std::strlen(ext), std::string::npos, ext) == 0)
            return true;
    return name == "report.md";
}
}  // namespace

int cmd_report(const std::vector<std::string>& args) {
    po::options_description desc("report options");
    // clang-format off
    desc.add_options()
        ("db", po::value<std::string>()->default_value("results/seqalloc.db"),
         "SQLite results database")
        ("out", po::value<std::string>()->default_value("docs/figures"),
         "folder for the figures and report.md")
        ("campaign", po::value<std::string>(),
         "only the runs of this campaign (default: every run in the database)")
        ("json", "print the files written as JSON");
    // clang-format on
    po::variables_map vm;
    if (parse_or_help(
            args, desc, vm, "seqalloc report [--db F] [--out DIR] [--campaign NAME]",
            "Draws Figs. 9-13 of the paper from the database with gnuplot (SVG and PNG) and "
            "writes\n"
            "DIR/report.md: every figure's numbers, the paper's printed bounds beside ours.\n"
            "Fig. 9a/9b/10a/10b: cases 1-4 at 5 robots; Fig. 11: case 1 at 7 and 9 robots;\n"
            "Fig. 12: the three lower bounds against the robot count for n_sh = 60 (case 1) and 30 "
            "(case 2);\n"
            "Fig. 13: T_greedy - T_dqn bound against the robot count.\n"
            "Partitioned rollout (Fig. 14, scenarios/scaling.ini): a table of every rollout with\n"
            "partition=groups beside its base on the same pipelines, and scaling_diff, "
            "scaling_wall.\n"
            "Robot failures (mtbf > 0 or a failures list): a table of every such configuration\n"
            "beside the no-failure runs on the same pipelines, and failure_mtbf_N (one a "
            "policy).\n"
            "Distance to the optimum (runs with an instance bound, optimum runs of seqalloc\n"
            "optimum): the gap to the instance bound and to the optimum of the same run, and\n"
            "optimum_gap_rN (gap against n_s, one per robot count).\n"
            "Groups are whole configurations (scenario parameters, policy and its options, "
            "robots);\n"
            "variants of one policy are labelled by their options. gnuplot runs without a shell."))
        return kExitOk;
    const std::string db_path = vm["db"].as<std::string>();
    const fs::path out = vm["out"].as<std::string>();
    const std::string campaign = vm.count("campaign") ? vm["campaign"].as<std::string>() : "";
    std::error_code ec;
    if (db_path.empty()) throw InputError("--db: must name a file");
    if (const std::string why = InputFile::problem_of(db_path); !why.empty())
        throw InputError(fmt::format("--db {}: {}", keys::escaped(db_path), why));
    refuse_folder_over_inputs("--out", out.string(), report_writes, {{"--db", db_path, true}});
    const auto groups = load_report_groups(db_path, campaign);
    fs::create_directories(out, ec);
    if (ec)
        throw InputError(fmt::format("--out {}: cannot create: {}", out.string(), ec.message()));

    const auto gnuplot = find_program("gnuplot");
    const std::string header = fmt::format(
        "# seqalloc report\n\nFrom `{}`{}, drawn by `seqalloc report`. Completion times in time "
        "steps, mean ± sd over "
        "n runs; bounds from eqs. (2), (3), (13). *Paper* columns: the values printed in §V of Guo "
        "& Ofori (blank where "
        "the paper gives none).\n\n",
        db_path, campaign.empty() ? "" : " (campaign `" + campaign + "`)");
    const ReportFiles files =
        write_report(groups, out, header, gnuplot, load_scaling_rows(db_path, campaign),
                     load_failure_rows(db_path, campaign), load_optimum_section(db_path, campaign));
    if (vm.count("json")) {
        print_json(nlohmann::json{{"written", files.written},
                                  {"missing", files.missing},
                                  {"failed", files.failed},
                                  {"gnuplot", gnuplot.has_value()}});
    } else {
        std::cout << fmt::format(
            "report: {} files in {} ({} figures missing data{})\n", files.written.size(),
            out.string(), files.missing.size(),
            files.missing.empty() ? "" : ": " + fmt::format("{}", fmt::join(files.missing, ", ")));
    }
    if (!gnuplot) {
        std::cerr << "seqalloc report: gnuplot not found in PATH (Debian: apt-get install "
                     "gnuplot-nox); wrote data, "
                     "scripts and report.md only\n";
        return kExitFailure;
    }
    if (!files.failed.empty()) {
        std::cerr << fmt::format("seqalloc report: gnuplot failed for {} (see {}/NAME.gp.log)\n",
                                 fmt::join(files.failed, ", "), out.string());
        return kExitFailure;
    }
    return kExitOk;
}

}  // namespace seqalloc::cli
