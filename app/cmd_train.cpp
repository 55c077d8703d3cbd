// seqalloc train — collect experience, train a learning policy offline, write its model.
//
// The training loop lives in the plugin (seqalloc/trainer.hpp); this command is its
// host: it owns the simulator (core/runtime/experience.hpp), the greedy baseline, the progress
// line and the database (results/experience_store.hpp).
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.hpp"
#include "app/no_overwrite.hpp"
#include "app/policy_options.hpp"
#include "core/campaign/campaign.hpp"
#include "core/config/scenario_io.hpp"
#include "core/config/sha256.hpp"
#include "core/runtime/experience.hpp"
#include "results/experience_store.hpp"
#include "results/result_store.hpp"
#include "seqalloc/input_file.hpp"
#include "seqalloc/trainer.hpp"

namespace seqalloc::cli {

namespace {

class CliHost final : public TrainerHost {
public:
    CliHost(const ScenarioDef& def, PolicyPtr baseline, bool verbose)
        : collector_(def, def.seed),
          info_(def.info()),
          baseline_(std::move(baseline)),
          verbose_(verbose),
          tty_(isatty(STDERR_FILENO) != 0),
          start_(now_seconds()) {}

    const ScenarioInfo& scenario() const override { return info_; }
    Rng training_rng() const override { return collector_.training_rng(); }
    Policy& baseline() override { return *baseline_; }

    CollectStats collect(Policy& behaviour, const StateEncoder& encoder, std::size_t tuples,
                         double gamma, std::vector<Transition>& out) override {
        const std::size_t before = out.size();
        const CollectStats st = collector_.collect(behaviour, encoder, tuples, gamma, out);
        recorded_.insert(recorded_.end(), out.begin() + static_cast<std::ptrdiff_t>(before),
                         out.end());
        runs_ += st.runs;
        return st;
    }
    CollectStats evaluate(Policy& behaviour, int runs) override {
        return collector_.evaluate(behaviour, runs);
    }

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
            std::fprintf(stderr, "\rtrain  updates %lld/%lld  loss %.5f  %.0f/s  ETA %.0fs   ",
                         static_cast<long long>(done), static_cast<long long>(total), loss, rate,
                         eta);
            line_open_ = true;
        } else {
            const std::int64_t decile = done * 10 / total;
            if (decile == last_decile_) return;
            last_decile_ = decile;
            std::fprintf(stderr, "train  updates %lld/%lld  loss %.5f  ETA %.0fs\n",
                         static_cast<long long>(done), static_cast<long long>(total), loss, eta);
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
    PolicyPtr create_policy(const std::string& spec, const PolicyConfig& config) override {
        return collector_.host().create_policy(spec, config);
    }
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

po::options_description train_options() {
    po::options_description desc("train options");
    // clang-format off
    desc.add_options()
        ("out", po::value<std::string>()->value_name("MODEL"), "model file to write (required)")
        ("experiences", po::value<std::string>()->value_name("N"),
         "greedy experience tuples to collect (dqn default 10000)")
        ("updates", po::value<std::string>()->value_name("N"),
         "minibatch updates (dqn default 20000)")
        ("preset", po::value<std::string>()->value_name("P"),
         "training preset of the plugin (dqn: robust | paper | iterated | value)")
        ("from-policy", po::value<std::string>()->value_name("P"),
         "collect the experience with policy P instead of greedy (policy iteration: rollout)")
        ("base-model", po::value<std::string>()->value_name("MODEL"),
         "with --from-policy rollout: the DQN model of its base (base=dqn model=MODEL)")
        ("from-opt", po::value<std::vector<std::string>>()->value_name("K=V")->composing(),
         "an option for --from-policy, repeatable");
    // clang-format on
    add_common_options(desc, "SQLite database: the model row and every experience tuple",
                       "train only; write nothing but the model file",
                       "scenario (INI keys; flags override the file; --seed is the training seed)");
    return desc;
}

const seqalloc_trainer_v1& trainer_of(const PolicyLibrary& lib) {
    if (!lib.plugin().trainer)
        throw InputError(fmt::format(
            "--policy {}: the plugin has no trainer (seqalloc policies marks trainable ones)",
            lib.name()));
    const seqalloc_trainer_v1& trainer = *lib.plugin().trainer;
    if (trainer.api_version != SEQALLOC_TRAINER_API_VERSION ||
        trainer.struct_size < sizeof(seqalloc_trainer_v1) || !trainer.train)
        throw PluginError(fmt::format(
            "policy plugin {}: trainer built for another trainer API; rebuild it", lib.path()));
    return trainer;
}

// The trainer's options (checked against what the plugin declares), and in `text` what the
// user gave, as stored with the model.
PolicyConfig trainer_config(const po::variables_map& vm, const PolicyLibrary& lib,
                            const ScenarioDef& def, std::string& text) {
    std::vector<std::string> opts;
    if (vm.count("policy-opt")) opts = vm["policy-opt"].as<std::vector<std::string>>();
    PolicyConfig cfg = parse_policy_opts(opts);
    if (vm.count("experiences"))
        set_shorthand(cfg, "experiences", "--experiences",
                      std::to_string(parse_integer(
                          "experiences", vm["experiences"].as<std::string>(), 1, 100'000'000)));
    if (vm.count("updates"))
        set_shorthand(cfg, "updates", "--updates",
                      std::to_string(parse_integer("updates", vm["updates"].as<std::string>(), 0,
                                                   1'000'000'000)));
    if (vm.count("preset"))
        set_shorthand(cfg, "preset", "--preset", vm["preset"].as<std::string>());
    text = join_options(cfg.values);
    cfg = lib.checked(cfg, kOptionTrain);  // unknown keys, ranges: before anything runs
    if (cfg.has("init")) {  // the parent of a fine-tuned model (policy iteration), by content
        const std::string init = cfg.get("init");
        // A regular file: hashing a device such as /dev/zero never ends, a FIFO blocks.
        if (const std::string why = InputFile::problem_of(init); !why.empty())
            throw InputError(
                fmt::format("policy option {}.init = {}: cannot open: {} (a model file)",
                            lib.name(), keys::escaped(init), why));
        cfg.values["init_sha256"] = sha256_file_hex(init);
    }
    cfg.values.insert_or_assign(kHostApiKey, std::string("2"));  // this host has create_policy
    cfg.values["scenario_name"] = def.name;
    cfg.values["scenario_hash"] = def.hash();
    return cfg;
}

// The policy that collects the experience: greedy, or --from-policy (policy iteration, Fig. 8;
// docs/rollout.md), whose options are checked like any run's. Appends them to `text`.
PolicyPtr behaviour_policy(const po::variables_map& vm, const ScenarioDef& def, std::string& text) {
    const bool from = vm.count("from-policy") != 0;
    const PolicyLibrary& lib =
        PolicyLibrary::cached(from ? vm["from-policy"].as<std::string>() : "greedy");
    PolicyConfig cfg;
    if (vm.count("from-opt"))
        cfg = parse_policy_opts(vm["from-opt"].as<std::vector<std::string>>(), "--from-opt");
    if (vm.count("base-model")) {
        if (!from) throw InputError("--base-model needs --from-policy (e.g. rollout)");
        set_shorthand(cfg, "model", "--base-model", vm["base-model"].as<std::string>(),
                      "--from-opt");
        if (!cfg.has("base")) cfg.values["base"] = "dqn";
    }
    for (const auto& [k, v] : cfg.values) text += ";from." + k + "=" + v;
    if (from) text += ";from=" + lib.name();
    const PolicySpec spec{&lib, lib.checked(cfg, kOptionRun), ""};
    probe_policy(spec, def);  // a base policy's model too, before any training
    return lib.create(spec.config);
}

// The model is written to `<out>.partial` and renamed when the trainer succeeds, so `out` is
// never a half-written model. Checked (and the partial file created) before any training.
std::string partial_model_path(const std::string& out) {
    if (out.empty()) throw InputError("--out: must name a file");
    std::error_code ec;
    if (std::filesystem::is_directory(out, ec))
        throw InputError(
            fmt::format("--out {}: is a folder; name the model file", keys::escaped(out)));
    require_folder_of(out, "--out");
    const std::string partial = out + ".partial";
    if (!std::ofstream(partial, std::ios::binary | std::ios::trunc))
        throw InputError(
            fmt::format("--out {}: cannot write {}", keys::escaped(out), keys::escaped(partial)));
    return partial;
}

struct Trained {
    std::string sha256;
    double seconds = 0;
};

Trained run_trainer(const seqalloc_trainer_v1& trainer, const PolicyLibrary& lib, CliHost& host,
                    const PolicyConfig& cfg, const std::string& out) {
    const std::string partial = partial_model_path(out);
    char err[512] = {0};
    const double t0 = now_seconds();
    int rc = 1;
    try {
        rc = trainer.train(&host, &cfg, partial.c_str(), err, sizeof err);
    } catch (...) {
        std::filesystem::remove(partial);
        throw;
    }
    Trained t{"", now_seconds() - t0};
    host.end_line();
    if (rc != 0) {
        std::filesystem::remove(partial);
        if (rc == kExitInput) throw InputError(fmt::format("--policy {}: {}", lib.name(), err));
        throw std::runtime_error(fmt::format("trainer of {}: {}", lib.name(), err));
    }
    std::filesystem::rename(partial, out);
    t.sha256 = sha256_file_hex(out);
    return t;
}

// The model row and every experience tuple, in one transaction. Returns the model id.
std::int64_t store_model(ResultStore& store, const po::variables_map& vm, const PolicyLibrary& lib,
                         const ScenarioDef& def, const CliHost& host, const std::string& out,
                         const Trained& t, const std::string& config_text,
                         const PolicyConfig& config) {
    auto tx = store.begin();
    CampaignInfo info;
    info.name = fmt::format("train {} {}", lib.name(), def.name);
    info.kind = "train";
    info.command_line = command_line();
    if (vm.count("scenario")) info.source_text = read_file(vm["scenario"].as<std::string>());
    const std::int64_t campaign_id = store.add_campaign(info);
    ExperienceStore xs(store.db());
    ModelRecord m;
    m.path = std::filesystem::absolute(out).string();
    m.sha256 = t.sha256;
    m.policy = lib.name();
    m.policy_version = lib.version();
    m.policy_config = config_text;
    m.scenario = def.name;
    m.scenario_hash = def.hash();
    m.seed = def.seed;
    m.tuples = static_cast<std::int64_t>(host.recorded().size());
    m.updates = host.updates();
    m.train_seconds = t.seconds;
    m.header = host.header();
    m.parent_sha256 = config.get("init_sha256");
    const std::int64_t model_id = xs.add_model(campaign_id, m);
    xs.add_experience(model_id, def.seed, host.recorded());
    tx.commit();
    return model_id;
}

void print_trained(bool json, const PolicyLibrary& lib, const ScenarioDef& def, const CliHost& host,
                   const std::string& out, const Trained& t, const ResultStore* store,
                   std::int64_t model_id) {
    if (json) {
        print_json({{"model", out},
                    {"sha256", t.sha256},
                    {"policy", lib.name()},
                    {"scenario", def.name},
                    {"seed", def.seed},
                    {"tuples", host.recorded().size()},
                    {"training_runs", host.runs()},
                    {"updates", host.updates()},
                    {"final_loss", host.last_loss()},
                    {"train_seconds", t.seconds},
                    {"db", store ? nlohmann::json(store->path()) : nlohmann::json(nullptr)},
                    {"model_id", model_id}});
        return;
    }
    std::cout << fmt::format("{}: trained {} on {} (seed {}) in {:.1f}s\n", out, lib.name(),
                             def.name, def.seed, t.seconds)
              << fmt::format("  tuples {} from {} training runs, {} updates, final loss {:.5f}\n",
                             host.recorded().size(), host.runs(), host.updates(), host.last_loss())
              << fmt::format("  sha256 {}\n", t.sha256);
    if (store)
        std::cout << fmt::format("  stored model {} and its tuples in {}\n", model_id,
                                 store->path());
}

// What train reads: the model must not be written over any of it.
std::vector<ReadPath> train_inputs(const po::variables_map& vm, const PolicyConfig& cfg) {
    std::vector<ReadPath> in;
    if (!vm.count("no-store")) in.push_back({"--db", vm["db"].as<std::string>(), true});
    for (const char* key : {"scenario", "base-model", "model"})
        if (vm.count(key)) in.push_back({fmt::format("--{}", key), vm[key].as<std::string>()});
    // Plugins given by path, and every option value that names an existing file (a model, a
    // value network, a base's model): each is read, so none may be the output.
    for (const char* key : {"policy", "from-policy"})
        if (vm.count(key)) in.push_back({fmt::format("--{}", key), vm[key].as<std::string>()});
    const auto add_files = [&](const PolicyConfig& c, const char* flag) {
        std::error_code ec;
        for (const auto& [k, v] : c.values)
            if (!v.empty() && std::filesystem::exists(v, ec))
                in.push_back({fmt::format("{} {}", flag, k), v});
    };
    add_files(cfg, "--policy-opt");
    if (vm.count("from-opt"))
        add_files(parse_policy_opts(vm["from-opt"].as<std::vector<std::string>>(), "--from-opt"),
                  "--from-opt");
    return in;
}

}  // namespace

int cmd_train(const std::vector<std::string>& args) {
    const po::options_description desc = train_options();
    po::variables_map vm;
    if (parse_or_help(args, desc, vm,
                      "seqalloc train --policy dqn --scenario FILE [--experiences N] [--updates N] "
                      "[--seed S] [--db F] --out MODEL [--json]",
                      "Runs training simulations (run numbers 2^63 + i: never an evaluation run, "
                      "which `seqalloc run`\n"
                      "limits to < 2^62), first with the greedy baseline, hands every decision's "
                      "transition to the\n"
                      "plugin's trainer, and writes the trained model (to MODEL.partial, renamed "
                      "when training\n"
                      "succeeds). Plugin options go in --policy-opt K=V (dqn: docs/dqn.md). The "
                      "model and its\n"
                      "experience tuples are stored in the database."))
        return kExitOk;

    const ScenarioDef def = scenario_from(vm);
    if (!vm.count("out")) throw InputError("--out MODEL is required");
    const std::string out = vm["out"].as<std::string>();
    if (!vm.count("policy"))
        throw InputError(
            "--policy is required (a trainable plugin, e.g. dqn; see seqalloc policies)");
    const PolicyLibrary lib = PolicyLibrary::open(vm["policy"].as<std::string>());
    const seqalloc_trainer_v1& trainer = trainer_of(lib);
    std::string config_text;
    PolicyConfig cfg = trainer_config(vm, lib, def, config_text);
    if (vm.count("from-policy")) cfg.values["from"] = vm["from-policy"].as<std::string>();
    PolicyPtr behaviour = behaviour_policy(vm, def, config_text);
    const bool store_it = !vm.count("no-store");
    if (store_it) check_store_target(vm["db"].as<std::string>());
    // The model, its .partial, and the improve round's scratch folder beside it (dqn).
    refuse_overwriting_inputs("--out", out,
                              {out, out + ".partial", out + ".partial.improve", out + ".improve"},
                              train_inputs(vm, cfg));

    const bool json = vm.count("json") != 0;
    CliHost host(def, std::move(behaviour), !json && !vm.count("quiet"));
    const Trained t = run_trainer(trainer, lib, host, cfg, out);
    std::unique_ptr<ResultStore> store;
    std::int64_t model_id = 0;
    if (store_it) {
        store = open_store(vm["db"].as<std::string>());
        model_id = store_model(*store, vm, lib, def, host, out, t, config_text, cfg);
    }
    print_trained(json, lib, def, host, out, t, store.get(), model_id);
    return kExitOk;
}

}  // namespace seqalloc::cli
