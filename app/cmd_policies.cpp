// seqalloc policies — the plugins found in the plugin folders, or one plugin's options.
#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.hpp"
#include "core/runtime/plugin_loader.hpp"

namespace seqalloc::cli {

namespace {

std::string uses(const Option& o) {
    const bool run = (o.flags & kOptionRun) != 0, train = (o.flags & kOptionTrain) != 0;
    return run && train ? "run, train" : train ? "train" : "run";
}

// The declared options of one plugin (name, type, default, range, help), as a table or JSON.
int list_options(const std::string& spec, bool json) {
    const PolicyLibrary lib = PolicyLibrary::open(spec);
    nlohmann::json all = nlohmann::json::array();
    for (const Option& o : lib.options())
        all.push_back({{"name", o.name},
                       {"type", option_type_name(o.type)},
                       {"default", o.fallback ? o.fallback : ""},
                       {"range", option_range(o)},
                       {"use", uses(o)},
                       {"help", o.help ? o.help : ""}});
    if (json) {
        print_json({{"name", lib.name()},
                    {"version", lib.version()},
                    {"declares_options", lib.declares_options()},
                    {"options", all}});
        return kExitOk;
    }
    std::cout << fmt::format("{} {} ({})\n", lib.name(), lib.version(), lib.path());
    if (!lib.declares_options())
        std::cout << "  declares no options (built for an older plugin API): options are passed "
                     "unchecked\n";
    else if (all.empty())
        std::cout << "  no options\n";
    for (const auto& o : all)
        std::cout << fmt::format(
            "  {:<13} {:<7} {:<10} {:<6} {}\n      {}\n", o["name"].get<std::string>(),
            o["type"].get<std::string>(),
            o["default"].get<std::string>().empty() ? "-" : o["default"].get<std::string>(),
            o["use"].get<std::string>() == "run" ? "" : o["use"].get<std::string>(),
            o["help"].get<std::string>(), o["range"].get<std::string>());
    return kExitOk;
}

}  // namespace

int cmd_policies(const std::vector<std::string>& args) {
    po::options_description desc("policies options");
    desc.add_options()("json", "print JSON")(
        "policy", po::value<std::string>()->value_name("P"),
        "list the options of one plugin (a name or a path to a .so)");
    po::variables_map vm;
    if (parse_or_help(
            args, desc, vm, "seqalloc policies [--policy P] [--json]",
            "Lists the policy plugins (seqalloc_<name>.so) in $SEQALLOC_PLUGIN_PATH, <exe "
            "dir>/plugins\n"
            "and <exe dir>/../lib/seqalloc/plugins. Any of them is usable as --policy <name>; a "
            "plugin\n"
            "elsewhere is usable as --policy ./path/to/lib.so. With --policy P: the options P "
            "declares\n"
            "(name, type, default, use, help, range), the only keys --policy-opt accepts for it."))
        return kExitOk;
    if (vm.count("policy"))
        return list_options(vm["policy"].as<std::string>(), vm.count("json") != 0);
    nlohmann::json all = nlohmann::json::array();
    for (const auto& name : PolicyLibrary::discover()) {
        try {
            const PolicyLibrary lib = PolicyLibrary::open(name);
            all.push_back({{"name", lib.name()},
                           {"version", lib.version()},
                           {"path", lib.path()},
                           {"trainable", lib.plugin().trainer != nullptr}});
        } catch (const PluginError& e) {
            all.push_back({{"name", name}, {"error", e.what()}});
        }
    }
    if (vm.count("json")) {
        print_json(all);
        return kExitOk;
    }
    if (all.empty()) std::cout << "no policy plugins found in the plugin folders\n";
    for (const auto& p : all) {
        if (p.contains("error"))
            std::cout << fmt::format("  {:<10} (cannot load: {})\n", p["name"].get<std::string>(),
                                     p["error"].get<std::string>());
        else
            std::cout << fmt::format("  {:<10} {:<8} {}{}\n", p["name"].get<std::string>(),
                                     p["version"].get<std::string>(), p["path"].get<std::string>(),
                                     p["trainable"].get<bool>() ? "  (trainable)" : "");
    }
    return kExitOk;
}

}  // namespace seqalloc::cli
