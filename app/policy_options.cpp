#include "app/policy_options.hpp"

#include <fmt/format.h>

#include "core/campaign/campaign.hpp"
#include "core/config/scenario.hpp"

namespace seqalloc::cli {

namespace po = boost::program_options;

void add_policy_options(po::options_description& desc) {
    desc.add_options()
        ("policy", po::value<std::string>()->value_name("P"), "policy plugin: a name (seqalloc policies) or a path to a .so")
        ("policy-opt", po::value<std::vector<std::string>>()->value_name("K=V")->composing(),
         "an option for the policy, repeatable (e.g. --policy-opt model=m.bin); the keys and ranges "
         "the plugin declares are listed by seqalloc policies --policy P")
        ("model", po::value<std::string>()->value_name("FILE"), "shorthand for --policy-opt model=FILE")
        ("base", po::value<std::string>()->value_name("P"), "shorthand for --policy-opt base=P (the rollout's base policy)");
}

PolicyConfig parse_policy_opts(const std::vector<std::string>& opts) {
    PolicyConfig c;
    for (const auto& o : opts) {
        const auto eq = o.find('=');
        if (eq == std::string::npos || eq == 0)
            throw InputError(fmt::format("--policy-opt {}: must be KEY=VALUE", o));
        c.values[o.substr(0, eq)] = o.substr(eq + 1);
    }
    return c;
}

LoadedPolicy load_policy(const po::variables_map& vm, const char* key) {
    if (!vm.count(key)) throw InputError(fmt::format("--{} is required (see seqalloc policies)", key));
    LoadedPolicy out;
    out.library = std::make_unique<PolicyLibrary>(PolicyLibrary::open(vm[key].as<std::string>()));
    std::vector<std::string> opts;
    if (vm.count("policy-opt")) opts = vm["policy-opt"].as<std::vector<std::string>>();
    out.spec.config = parse_policy_opts(opts);
    if (vm.count("model")) out.spec.config.values["model"] = vm["model"].as<std::string>();
    if (vm.count("base")) out.spec.config.values["base"] = vm["base"].as<std::string>();
    out.spec.config_text = join_options(out.spec.config.values);
    out.spec.library = out.library.get();
    out.library->create(out.spec.config);  // fail now (options, model), not in a worker thread
    return out;
}

}  // namespace seqalloc::cli
