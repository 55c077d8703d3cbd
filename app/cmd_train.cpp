// seqalloc train — collect experience, train a learning policy offline, write its model.
//
// The training loop lives in the plugin (seqalloc/trainer.hpp); this command is its
// host: it owns the simulator (core/runtime/experience.hpp), the greedy baseline, the progress
// line and the database (results/experience_store.hpp).
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.hpp"
#include "app/policy_options.hpp"
#include "core/campaign/campaign.hpp"
#include "core/runtime/experience.hpp"
#include "core/config/scenario_io.hpp"
#include "core/config/sha256.hpp"
#include "results/experience_store.hpp"
#include "results/result_store.hpp"
#include "seqalloc/trainer.hpp"

namespace seqalloc::cli {

namespace {

class CliHost final : public TrainerHost {
public:
    CliHost(const ScenarioDef& def, PolicyPtr baseline, bool verbose)
        : collector_(def, def.seed), info_(def.info()), baseline_(std::move(baseline)), verbose_(verbose),
          tty_(isatty(STDERR_FILENO) != 0), start_(now_seconds()) {}

    const ScenarioInfo& scenario() const override { return info_; }
    Rng training_rng() const override { return collector_.training_rng(); }
    Policy& baseline() override { return *baseline_; }

    CollectStats collect(Policy& behaviour, const StateEncoder& encoder, std::size_t tuples, double gamma,
                         std::vector<Transition>& out) override {
        const std::size_t before = out.size();
        const CollectStats st = collector_.collect(behaviour, encoder, tuples, gamma, out);
        recorded_.insert(recorded_.end(), out.begin() + static_cast<std::ptrdiff_t>(before), out.end());
        runs_ += st.runs;
        return st;
    }
    CollectStats evaluate(Policy& behaviour, int runs) override { return collector_.evaluate(behaviour, runs); }

    void progress(std::int64_t done, std::int64_t total, double loss) override {
        last_loss_ = loss;
        updates_ = done;
        if (!verbose_ || total <= 0) return;
        const double t = now_seconds();
        if (phase_start_ < 0 || done < phase_done_) {
            phase_start_ = t;
            phase_done_ = done;
        }
        const double rate = (done - phase_done_) / std::max(1e-9, t - phase_start_);
        const double eta = rate > 0 ? (total - done) / rate : 0;
        if (tty_) {
            if (done != total && t - last_ < 0.2) return;
            last_ = t;
            std::fprintf(stderr, "\rtrain  updates %lld/%lld  loss %.5f  %.0f/s  ETA %.0fs   ", static_cast<long long>(done),
                         static_cast<long long>(total), loss, rate, eta);
            line_open_ = true;
        } else {
            const std::int64_t decile = done * 10 / total;
            if (decile == last_decile_) return;
            last_decile_ = decile;
            std::fprintf(stderr, "train  updates %lld/%lld  loss %.5f  ETA %.0fs\n", static_cast<long long>(done),
                         static_cast<long long>(total), loss, eta);
        }
        std::fflush(stderr);
    }
    void log(const std::string& line) override {
        if (!verbose_) return;
        if (line_open_) std::fprintf(stderr, "\n");
        line_open_ = false;
        std::fprintf(stderr, "train  %s (%.1fs)\n", line.c_str(), now_seconds() - start_);
    }
    void model_info(const std::string& text) override { header_ = text; }
    void end_line() {
        if (line_open_) std::fprintf(stderr, "\n");
        line_open_ = false;
    }

    const std::vector<Transition>& recorded() const noexcept { return recorded_; }
    const std::string& header() const noexcept { return header_; }
    std::uint64_t runs() const noexcept { return runs_; }
    std::int64_t updates() const noexcept { return updates_; }
    double last_loss() const noexcept { return last_loss_; }

private:
    ExperienceCollector collector_;
    ScenarioInfo info_;
    PolicyPtr baseline_;
    bool verbose_, tty_;
    double start_, last_ = -1, phase_start_ = -1, last_loss_ = 0;
    std::int64_t phase_done_ = 0, last_decile_ = -1, updates_ = 0;
    bool line_open_ = false;
    std::vector<Transition> recorded_;
    std::string header_;
    std::uint64_t runs_ = 0;
};

}  // namespace

int cmd_train(const std::vector<std::string>& args) {
    po::options_description desc("train options");
    desc.add_options()
        ("out", po::value<std::string>()->value_name("MODEL"), "model file to write (required)")
        ("experiences", po::value<std::string>()->value_name("N"), "greedy experience tuples to collect (dqn default 10000)")
        ("updates", po::value<std::string>()->value_name("N"), "minibatch updates (dqn default 20000)")
        ("preset", po::value<std::string>()->value_name("P"), "training preset of the plugin (dqn: paper | iterated)")
        ("from-policy", po::value<std::string>()->value_name("P"), "collect the experience with policy P instead of greedy (policy iteration: rollout)")
        ("base-model", po::value<std::string>()->value_name("MODEL"), "with --from-policy rollout: the DQN model of its base (base=dqn model=MODEL)")
        ("from-opt", po::value<std::vector<std::string>>()->value_name("K=V")->composing(), "an option for --from-policy, repeatable")
        ("db", po::value<std::string>()->default_value("results/seqalloc.db"), "SQLite database: the model row and every experience tuple")
        ("no-store", "train only; write nothing but the model file")
        ("json", "print one JSON object instead of the text summary")
        ("quiet,q", "no progress line");
    add_policy_options(desc);
    po::options_description scen("scenario (INI keys; flags override the file; --seed is the training seed)");
    add_scenario_options(scen);
    desc.add(scen);
    po::variables_map vm;
    if (parse_or_help(args, desc, vm,
                      "seqalloc train --policy dqn --scenario FILE [--experiences N] [--updates N] [--seed S] [--db F] --out MODEL [--json]",
                      "Runs training simulations (run numbers 2^63 + i: never an evaluation run, which `seqalloc run`\n"
                      "limits to < 2^62), first with the greedy baseline, hands every decision's transition to the\n"
                      "plugin's trainer, and writes the trained model. Plugin options go in --policy-opt K=V\n"
                      "(dqn: docs/dqn.md). The model and its experience tuples are stored in the database."))
        return kExitOk;

    const ScenarioDef def = scenario_from(vm);
    if (!vm.count("out")) throw InputError("--out MODEL is required");
    const std::string out = vm["out"].as<std::string>();
    const bool json = vm.count("json") != 0;
    if (!vm.count("policy")) throw InputError("--policy is required (a trainable plugin, e.g. dqn; see seqalloc policies)");
    const PolicyLibrary lib = PolicyLibrary::open(vm["policy"].as<std::string>());
    if (!lib.plugin().trainer)
        throw InputError(fmt::format("--policy {}: the plugin has no trainer (seqalloc policies marks trainable ones)", lib.name()));
    const seqalloc_trainer_v1& trainer = *lib.plugin().trainer;
    if (trainer.api_version != SEQALLOC_TRAINER_API_VERSION || trainer.struct_size < sizeof(seqalloc_trainer_v1) || !trainer.train)
        throw PluginError(fmt::format("policy plugin {}: trainer built for another trainer API; rebuild it", lib.path()));

    std::vector<std::string> opts;
    if (vm.count("policy-opt")) opts = vm["policy-opt"].as<std::vector<std::string>>();
    PolicyConfig cfg = parse_policy_opts(opts);
    if (vm.count("experiences"))
        cfg.values["experiences"] = std::to_string(parse_integer("experiences", vm["experiences"].as<std::string>(), 1, 100'000'000));
    if (vm.count("updates"))
        cfg.values["updates"] = std::to_string(parse_integer("updates", vm["updates"].as<std::string>(), 0, 1'000'000'000));
    if (vm.count("preset")) cfg.values["preset"] = vm["preset"].as<std::string>();
    std::string config_text = join_options(cfg.values);
    cfg = lib.checked(cfg, kOptionTrain);  // unknown keys, ranges: before anything runs
    cfg.values["scenario_name"] = def.name;
    cfg.values["scenario_hash"] = def.hash();

    const PolicyLibrary greedy_lib = PolicyLibrary::open(vm.count("from-policy") ? vm["from-policy"].as<std::string>() : "greedy");
    PolicyConfig from_cfg;
    if (vm.count("from-opt")) from_cfg = parse_policy_opts(vm["from-opt"].as<std::vector<std::string>>());
    if (vm.count("base-model")) {
        if (!vm.count("from-policy")) throw InputError("--base-model needs --from-policy (e.g. rollout)");
        from_cfg.values["model"] = vm["base-model"].as<std::string>();
        if (!from_cfg.has("base")) from_cfg.values["base"] = "dqn";
    }
    // --from-policy (policy iteration, Fig. 8; docs/rollout.md): the behaviour policy that collects
    // the experience in place of greedy (training runs offer a host: the rollout's sandboxes).
    PolicyPtr behaviour = greedy_lib.create(from_cfg);
    for (const auto& [k, v] : from_cfg.values) config_text += ";from." + k + "=" + v;
    if (vm.count("from-policy")) config_text += ";from=" + greedy_lib.name();
    std::unique_ptr<ResultStore> store;
    if (!vm.count("no-store")) store = open_store(vm["db"].as<std::string>());
    {
        const auto parent = std::filesystem::path(out).parent_path();
        if (!parent.empty()) std::filesystem::create_directories(parent);
    }

    CliHost host(def, std::move(behaviour), !json && !vm.count("quiet"));
    char err[512] = {0};
    const double t0 = now_seconds();
    const int rc = trainer.train(&host, &cfg, out.c_str(), err, sizeof err);
    const double seconds = now_seconds() - t0;
    host.end_line();
    if (rc != 0) {
        if (rc == kExitInput) throw InputError(fmt::format("--policy {}: {}", lib.name(), err));
        throw std::runtime_error(fmt::format("trainer of {}: {}", lib.name(), err));
    }
    const std::string sha = sha256_file_hex(out);

    std::int64_t model_id = 0, campaign_id = 0;
    if (store) {
        auto tx = store->begin();
        CampaignInfo info;
        info.name = fmt::format("train {} {}", lib.name(), def.name);
        info.kind = "train";
        info.command_line = command_line();
        if (vm.count("scenario")) info.source_text = read_file(vm["scenario"].as<std::string>());
        campaign_id = store->add_campaign(info);
        ExperienceStore xs(store->db());
        ModelRecord m;
        m.path = std::filesystem::absolute(out).string();
        m.sha256 = sha;
        m.policy = lib.name();
        m.policy_version = lib.version();
        m.policy_config = config_text;
        m.scenario = def.name;
        m.scenario_hash = def.hash();
        m.seed = def.seed;
        m.tuples = static_cast<std::int64_t>(host.recorded().size());
        m.updates = host.updates();
        m.train_seconds = seconds;
        m.header = host.header();
        model_id = xs.add_model(campaign_id, m);
        xs.add_experience(model_id, def.seed, host.recorded());
        tx.commit();
    }
    if (json) {
        nlohmann::json j = {{"model", out},
                            {"sha256", sha},
                            {"policy", lib.name()},
                            {"scenario", def.name},
                            {"seed", def.seed},
                            {"tuples", host.recorded().size()},
                            {"training_runs", host.runs()},
                            {"updates", host.updates()},
                            {"final_loss", host.last_loss()},
                            {"train_seconds", seconds},
                            {"db", store ? nlohmann::json(store->path()) : nlohmann::json(nullptr)},
                            {"model_id", model_id}};
        print_json(j);
        return kExitOk;
    }
    std::cout << fmt::format("{}: trained {} on {} (seed {}) in {:.1f}s\n", out, lib.name(), def.name, def.seed, seconds)
              << fmt::format("  tuples {} from {} training runs, {} updates, final loss {:.5f}\n", host.recorded().size(),
                             host.runs(), host.updates(), host.last_loss())
              << fmt::format("  sha256 {}\n", sha);
    if (store) std::cout << fmt::format("  stored model {} and its tuples in {}\n", model_id, store->path());
    return kExitOk;
}

}  // namespace seqalloc::cli
