// seqalloc policies — the plugins found in the plugin folders.
#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.hpp"
#include "core/plugin_loader.hpp"

namespace seqalloc::cli {

int cmd_policies(const std::vector<std::string>& args) {
    po::options_description desc("policies options");
    desc.add_options()("json", "print a JSON array");
    po::variables_map vm;
    if (parse_or_help(args, desc, vm, "seqalloc policies [--json]",
                      "Lists the policy plugins (seqalloc_<name>.so) in $SEQALLOC_PLUGIN_PATH, <exe dir>/plugins\n"
                      "and <exe dir>/../lib/seqalloc/plugins. Any of them is usable as --policy <name>; a plugin\n"
                      "elsewhere is usable as --policy ./path/to/lib.so."))
        return kExitOk;
    nlohmann::json all = nlohmann::json::array();
    for (const auto& name : PolicyLibrary::discover()) {
        try {
            const PolicyLibrary lib = PolicyLibrary::open(name);
            all.push_back({{"name", lib.name()}, {"version", lib.version()}, {"path", lib.path()},
                           {"trainable", lib.plugin().trainer != nullptr}});
        } catch (const PluginError& e) {
            all.push_back({{"name", name}, {"error", e.what()}});
        }
    }
    if (vm.count("json")) {
        std::cout << all.dump() << "\n";
        return kExitOk;
    }
    if (all.empty()) std::cout << "no policy plugins found in the plugin folders\n";
    for (const auto& p : all) {
        if (p.contains("error"))
            std::cout << fmt::format("  {:<10} (cannot load: {})\n", p["name"].get<std::string>(), p["error"].get<std::string>());
        else
            std::cout << fmt::format("  {:<10} {:<8} {}{}\n", p["name"].get<std::string>(), p["version"].get<std::string>(),
                                     p["path"].get<std::string>(), p["trainable"].get<bool>() ? "  (trainable)" : "");
    }
    return kExitOk;
}

}  // namespace seqalloc::cli
