// app/cli.hpp — shared pieces of the seqalloc commands.
#pragma once
#include <boost/program_options.hpp>
#include <cstdio>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "results/store_target.hpp"  // require_folder_of, check_store_target, open_store

namespace seqalloc::cli {

namespace po = boost::program_options;

// Exit codes: 0 success, 1 internal failure, 2 bad input (named field, nothing written),
// 3 the database could not be read or written (read-only, locked, corrupt, disk full).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitInput = 2;
inline constexpr int kExitDatabase = 3;
inline constexpr const char* kExitCodesHelp =
    "exit codes: 0 ok; 1 internal failure, or no run finished; 2 bad input (one line naming\n"
    "the field and its range; nothing written); 3 database error (read-only, locked, corrupt, "
    "full)";

struct Command {
    const char* name;
    const char* summary;
    int (*main)(const std::vector<std::string>& args);
};

// Parses args against desc; prints --help and returns true when help was asked for.
// `hidden` options are parsed but not shown in --help; `positional` maps bare arguments.
bool parse_or_help(const std::vector<std::string>& args, const po::options_description& desc,
                   po::variables_map& vm, const char* usage, const char* details = nullptr,
                   const po::options_description* hidden = nullptr,
                   const po::positional_options_description* positional = nullptr);

// The whole file as text ("" when it is not a regular file that can be read; InputFile).
std::string read_file(const std::string& path);

// The whole command line, for provenance.
std::string& command_line();

// A progress line on stderr when it is a terminal; plain lines every 10% otherwise.
class Progress {
public:
    Progress(const char* what, std::size_t total, bool enabled);
    void update(std::size_t done);
    void finish();

private:
    const char* what_;
    std::size_t total_;
    bool enabled_, tty_;
    double start_, last_ = -1;
    std::size_t last_decile_ = 0;
};

double now_seconds();

// One JSON object on stdout, one line. Text that is not valid UTF-8 (a name from a file) is
// printed with U+FFFD in place of the bad bytes instead of failing after the work is done.
void print_json(const nlohmann::json& j);

int cmd_run(const std::vector<std::string>& args);
int cmd_bounds(const std::vector<std::string>& args);
int cmd_optimum(const std::vector<std::string>& args);
int cmd_policies(const std::vector<std::string>& args);
int cmd_train(const std::vector<std::string>& args);
int cmd_campaign(const std::vector<std::string>& args);
int cmd_merge(const std::vector<std::string>& args);
int cmd_report(const std::vector<std::string>& args);
int cmd_keys(const std::vector<std::string>& args);
int cmd_export(const std::vector<std::string>& args);

}  // namespace seqalloc::cli
