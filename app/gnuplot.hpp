// app/gnuplot.hpp — running gnuplot safely: no shell, and no database text as gnuplot code.
//
// Figure labels come from result databases (policy and scenario names), which may have been
// merged from anyone's files. Text reaches a script only through gp_string(), and gnuplot runs
// from an argument vector (fork/exec), so neither a shell nor gnuplot's backquote or `system`
// can be reached through a name.
//
//   if (auto gp = find_program("gnuplot")) run_gnuplot(*gp, dir, "fig9a.gp");
//   script << "plot 'x.dat' using 1:2 title " << gp_string(policy_name) << " noenhanced\n";
#pragma once
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace seqalloc::cli {

// The full path of `program` found in $PATH, or nullopt.
std::optional<std::filesystem::path> find_program(std::string_view program);

// Runs `gnuplot script` with `dir` as working directory, stdin from /dev/null and stderr into
// dir/script.log (removed when empty). Returns true when gnuplot exited with status 0.
bool run_gnuplot(const std::filesystem::path& gnuplot, const std::filesystem::path& dir,
                 const std::string& script);

// A single-quoted gnuplot string literal holding `text` for display: single quotes doubled
// (the only escape in single quotes, which also disable backquote substitution); control
// characters, backquotes, '@' and bytes outside printable ASCII become '?'.
std::string gp_string(std::string_view text);

// One figure of a report section: NAME.dat's content and the plot commands reading it.
struct PlotFile {
    std::string name, data, gnuplot;
};

}  // namespace seqalloc::cli
