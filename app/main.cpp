// seqalloc — the command-line front end. `seqalloc --help` lists the commands.
#include <fmt/format.h>

#include <SQLiteCpp/Exception.h>
#include <boost/program_options.hpp>
#include <iostream>
#include <string>
#include <vector>

#include "app/cli.hpp"
#include "core/config/scenario.hpp"
#include "core/runtime/plugin_loader.hpp"

using namespace seqalloc;
using namespace seqalloc::cli;

namespace {
const Command kCommands[] = {
    {"run", "Monte Carlo runs of one policy on one scenario, stored in SQLite", &cmd_run},
    {"optimum", "the exact clairvoyant optimum of small pipelines (branch and bound), stored",
     &cmd_optimum},
    {"bounds", "the lower bounds of eqs. (2), (3), (13) for a scenario", &cmd_bounds},
    {"policies", "list the policy plugins found, with their versions", &cmd_policies},
    {"train", "collect experience and train a learning policy (dqn) offline", &cmd_train},
    {"campaign", "expand a campaign file into runs and run the missing ones (resumable, shardable)",
     &cmd_campaign},
    {"merge", "combine result databases (e.g. campaign shards) into one", &cmd_merge},
    {"report", "the paper's figures (gnuplot SVG/PNG) and a Markdown table from a database",
     &cmd_report},
    {"export", "every run of a database as one wide table: CSV or JSON lines", &cmd_export},
    {"keys", "every scenario key with its default, range and unit (Markdown)", &cmd_keys},
};

void usage(std::ostream& out) {
    out << "seqalloc — sequential task allocation in connectivity-constrained robot networks\n\n"
           "usage: seqalloc <command> [options]    (seqalloc <command> --help for its "
           "options)\n\ncommands:\n";
    for (const auto& c : kCommands) out << fmt::format("  {:<10} {}\n", c.name, c.summary);
    out << "\n" << kExitCodesHelp << "\n";
}

std::string command_names() {
    std::string names;
    for (const auto& c : kCommands) names += (names.empty() ? "" : ", ") + std::string(c.name);
    return names;
}
}  // namespace

int main(int argc, char** argv) {
    for (int i = 0; i < argc; ++i) {
        if (i) command_line() += ' ';
        command_line() += argv[i];
    }
    if (argc < 2) {
        usage(std::cerr);
        return kExitInput;
    }
    const std::string name = argv[1];
    if (name == "--help" || name == "-h" || name == "help") {
        if (argc > 2)
            for (const auto& c : kCommands)
                if (argv[2] == std::string(c.name)) return c.main({"--help"});
        usage(std::cout);
        return kExitOk;
    }
    if (name == "--version") {
        std::cout << "seqalloc " << SEQALLOC_VERSION_STRING << "\n";
        return kExitOk;
    }
    std::vector<std::string> args(argv + 2, argv + argc);
    for (const auto& c : kCommands) {
        if (name != c.name) continue;
        // Every message is one line of printable text, whatever user text it quotes (most
        // callers escape already; escaping again changes nothing).
        const auto say = [&](const char* what) {
            std::cerr << "seqalloc " << name << ": " << keys::escaped(what, 1 << 16);
        };
        try {
            return c.main(args);
        } catch (const InputError& e) {
            say(e.what());
            std::cerr << "\n";
        } catch (const PluginError& e) {
            say(e.what());
            std::cerr << "\n";
        } catch (const PolicyError& e) {
            say(e.what());
            std::cerr << "\n";
        } catch (const boost::program_options::error& e) {
            say(e.what());
            std::cerr << " (see seqalloc " << name << " --help)\n";
        } catch (const SQLite::Exception& e) {
            say((std::string("database error: ") + e.what()).c_str());
            std::cerr << ((e.getErrorCode() & 0xff) == 11  // SQLITE_CORRUPT
                              ? " (the file is damaged: restore it from a copy)\n"
                              : " (is --db read-only, locked by another writer, or full?)\n");
            return kExitDatabase;
        } catch (const std::exception& e) {
            say((std::string("internal failure: ") + e.what()).c_str());
            std::cerr << "\n";
            return kExitFailure;
        }
        return kExitInput;
    }
    std::cerr << "seqalloc: unknown command '" << keys::escaped(name)
              << "' (commands: " << command_names() << "; see seqalloc --help)\n";
    return kExitInput;
}
