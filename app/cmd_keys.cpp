// seqalloc keys — the scenario and communication keys as Markdown tables (the docs' lists).
#include <iostream>

#include "app/cli.hpp"
#include "core/config/scenario_io.hpp"

namespace seqalloc::cli {

int cmd_keys(const std::vector<std::string>& args) {
    po::options_description desc("keys options");
    desc.add_options()("scenario", "only the scenario keys (docs/model.md)")(
        "comm", "only the communication keys (docs/protocols.md)");
    po::variables_map vm;
    if (parse_or_help(
            args, desc, vm, "seqalloc keys [--scenario | --comm]",
            "Prints every scenario key (name, default, range, unit, meaning) from the key tables\n"
            "the parser and the validator use; the docs' key lists are this output."))
        return kExitOk;
    const bool both = !vm.count("scenario") && !vm.count("comm");
    if (both || vm.count("scenario")) std::cout << scenario_keys_markdown();
    if (both) std::cout << "\n";
    if (both || vm.count("comm")) std::cout << comm_keys_markdown();
    return kExitOk;
}

}  // namespace seqalloc::cli
