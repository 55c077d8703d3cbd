// plugins/dqn/train.cpp — the DQN's offline trainer (§IV-D, docs/dqn.md): the host's
// transitions as n-step samples, a replay buffer, Double DQN updates on the network of
// dqn_policy.hpp, epsilon-greedy rounds and model selection, policy-iteration rounds (Fig. 8).
//
//   seqalloc train --policy dqn --scenario scenarios/case1.ini --out case1.dqn
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numeric>
#include <optional>
#include <seqalloc/trainer.hpp>
#include <stdexcept>

#include "dqn_policy.hpp"
#include "model.hpp"
#include "train.hpp"

namespace seqalloc::dqn {
namespace {

// ---------------------------------------------------------------- training

// Defaults: kDqnOptions (and the preset for updates, rounds, eval_runs).
struct TrainConfig {
    std::string preset;
    std::size_t tuples = 0;        // greedy tuples (§IV-D: 10,000)
    std::int64_t updates = 20000;  // minibatch updates in all
    int batch = 0;
    double gamma = 0;
    std::string discount;  // decision: y = R + gamma Q'; smdp: y = R_disc + gamma^tau Q'
    double lr = 0;
    int target_every = 0;
    double reward_scale = 0;
    std::size_t buffer = 0;  // replay capacity (oldest tuples dropped first)
    int rounds = 0;          // epsilon-greedy collection rounds with the current network
    std::size_t round_tuples = 0;
    double epsilon = 0;
    int eval_runs = 0;   // >0: keep the best network by mean completion on training-eval runs
    int nstep = 1;       // decisions of the same robot summed before the bootstrap
    bool value = false;  // preset=value: one output, V(s), trained by TD(0)
    std::string init;    // start from this model (fine-tuning)
    std::size_t parent_tuples = 0;
    double margin = 0;  // DQfD margin on the --from-policy behaviour's tuples
    int improve = 0;    // policy-iteration rounds at the end (the rollout over the network)
    std::string improve_rollout;
    std::int64_t improve_updates = 0;
    std::vector<int> hidden;
    float leak = 0;
};

// "128,64,32,32": the layer sizes, each a plain decimal in [1, kMaxWidth]. Bounded so that a
// typo cannot ask for a network that does not fit in memory.
std::vector<int> parse_hidden(const std::string& s) {
    constexpr std::size_t kMaxLayers = 16;
    constexpr int kMaxWidth = 4096;
    const auto bad = [&] {
        return std::invalid_argument("policy option dqn.hidden = " + s + ": must be 1 to " +
                                     std::to_string(kMaxLayers) + " layer sizes in [1, " +
                                     std::to_string(kMaxWidth) +
                                     "], comma-separated (e.g. 128,64,32,32)");
    };
    std::vector<int> out;
    std::size_t at = 0;
    while (at <= s.size()) {
        const auto comma = s.find(',', at);
        const std::string item =
            s.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
        if (item.empty() || item.size() > 4 ||
            item.find_first_not_of("0123456789") != std::string::npos)
            throw bad();
        const int v = std::stoi(item);
        if (v < 1 || v > kMaxWidth || out.size() == kMaxLayers) throw bad();
        out.push_back(v);
        if (comma == std::string::npos) break;
        at = comma + 1;
    }
    return out;
}

// The trainer's settings: the declared defaults, then the preset's, then the options given.
// Ranges and choices were checked by the host against kDqnOptions.
TrainConfig config_from(const PolicyConfig& given) {
    PolicyConfig c = given;
    fill_defaults(kDqnOptions, c, kOptionTrain);
    TrainConfig t;
    t.preset = c.text("preset");
    t.gamma = 0.25;
    if (t.preset == "robust") {
        // iterated with a longer view: the best of the means measured in docs/dqn.md.
        t.rounds = 6;
        t.updates = 40000;
        t.eval_runs = 50;
        t.gamma = 0.75;
    } else if (t.preset == "iterated") {
        // Offline greedy tuples, then epsilon-greedy rounds with the current network.
        t.rounds = 6;
        t.updates = 40000;
        t.eval_runs = 10;
    } else if (t.preset == "value") {
        // V(s) of the greedy tuples' policy by TD(0) (policy evaluation): one output, no
        // rounds, no selection (a value network does not act).
        t.value = true;
    } else if (t.preset !=
               "paper") {  // paper: §IV-D as written, 10,000 greedy tuples, offline only
        throw std::invalid_argument("preset '" + t.preset +
                                    "': known presets are robust, paper, iterated, value");
    }
    t.tuples = static_cast<std::size_t>(c.integer("experiences"));
    t.updates = c.get_int("updates", static_cast<int>(t.updates));
    t.batch = c.integer("batch");
    t.target_every = c.integer("target_every");
    t.rounds = c.get_int("rounds", t.rounds);
    t.round_tuples = static_cast<std::size_t>(
        c.get_int("round_tuples", t.preset == "robust" ? static_cast<int>(t.tuples) : 10000));
    t.buffer = static_cast<std::size_t>(c.integer("buffer"));
    t.eval_runs = c.get_int("eval_runs", t.eval_runs);
    t.gamma = c.get_double("gamma", t.gamma);
    t.lr = c.real("lr");
    t.epsilon = c.real("epsilon");
    t.reward_scale = c.real("reward_scale");
    t.leak = static_cast<float>(c.real("leak"));
    t.discount = c.text("discount");
    t.nstep = c.integer("nstep");
    t.init = c.get("init");
    t.margin = c.real("margin");
    t.improve = c.get_int("improve", t.preset == "robust" ? 1 : 0);
    t.improve_rollout = c.text("improve_rollout");
    t.improve_updates = c.get_int("improve_updates", static_cast<int>(t.updates));
    if (t.value && t.improve > 0)
        throw std::invalid_argument(
            "preset=value: a value network does not act, so improve must be 0");
    if (!t.init.empty())
        t.parent_tuples =
            static_cast<std::size_t>(c.get_int("parent_tuples", static_cast<int>(t.tuples)));
    t.hidden = parse_hidden(c.text("hidden"));
    if (t.value && (t.rounds > 0 || t.eval_runs > 0))
        throw std::invalid_argument(
            "preset=value: a value network does not act, so rounds and eval_runs must be 0");
    return t;
}

// One learning target: y = reward + disc * Q'(next_state), disc = 0 when the run ended within.
struct Sample {
    std::vector<float> state, next_state;
    int action = 0;
    double reward = 0;
    double disc = 0;
    bool demo = false;  // a demonstration (the margin loss applies)
};

// The host's transitions as n-step samples (docs/dqn.md): for each decision of a robot, the
// rewards of its next n decisions, discounted (decision: gamma a decision; smdp: gamma^tau),
// bootstrapped from the state of the n-th next decision. A robot's transitions come in its own
// time order (the host closes one when the robot next decides), runs one after the other.
std::vector<Sample> n_step(std::vector<Transition>&& ts, const TrainConfig& tc, bool demo) {
    const bool smdp = tc.discount == "smdp";
    std::map<std::pair<std::uint64_t, int>, std::vector<std::size_t>> chains;
    for (std::size_t i = 0; i < ts.size(); ++i) chains[{ts[i].run, ts[i].robot}].push_back(i);
    std::vector<Sample> out(ts.size());
    for (const auto& [key, chain] : chains) {
        for (std::size_t c = 0; c < chain.size(); ++c) {
            Sample& s = out[chain[c]];
            const Transition& first = ts[chain[c]];
            s.state = first.state;
            s.action = first.action;
            s.demo = demo;
            double w = 1;
            std::size_t last = c;
            for (std::size_t j = c; j < chain.size() && j < c + static_cast<std::size_t>(tc.nstep);
                 ++j) {
                const Transition& t = ts[chain[j]];
                s.reward += w * (smdp ? t.reward_disc : t.reward);
                w *= smdp ? std::pow(tc.gamma, t.duration) : tc.gamma;
                last = j;
                if (t.terminal) {
                    w = 0;
                    break;
                }
            }
            s.disc = w;
            s.next_state = ts[chain[last]].next_state;
        }
    }
    ts.clear();
    return out;
}

// Replay buffer of samples; minibatches are drawn uniformly with replacement.
class Replay {
public:
    explicit Replay(std::size_t capacity) : cap_(capacity) {}
    void add(std::vector<Sample>&& ss) {
        for (auto& t : ss) {
            if (data_.size() < cap_) {
                data_.push_back(std::move(t));
            } else {
                data_[head_] = std::move(t);
                head_ = (head_ + 1) % cap_;
            }
        }
        ss.clear();
    }
    std::size_t size() const noexcept { return data_.size(); }
    const Sample& at(std::size_t i) const { return data_[i]; }

private:
    std::size_t cap_, head_ = 0;
    std::vector<Sample> data_;
};

void fill_batch(const Replay& replay, const TrainConfig& tc, Rng& rng, Batch& b) {
    const int B = tc.batch;
    for (int j = 0; j < B; ++j) {
        const Sample& t = replay.at(rng.below(replay.size()));
        const auto uj = static_cast<std::size_t>(j);
        for (int i = 0; i < b.s.rows(); ++i) {
            b.s(i, j) = t.state[static_cast<std::size_t>(i)];
            b.s2(i, j) = t.next_state[static_cast<std::size_t>(i)];
        }
        b.a[uj] = tc.value ? 0 : t.action;  // a value network's one output
        b.demo[uj] = t.demo ? 1 : 0;
        b.r[uj] = static_cast<float>(tc.reward_scale * t.reward);
        b.disc[uj] = static_cast<float>(t.disc);
    }
}

// The model file's header: what the network encodes and how it was trained (docs/dqn.md).
std::map<std::string, std::string> model_header(const TrainConfig& tc, const ScenarioInfo& info,
                                                const PolicyConfig& cfg) {
    return {{"format", "seqalloc-dqn"},
            {"state", kStateDef},
            {"actions", tc.value ? kValueDef : kActionDef},
            {"k", std::to_string(info.reach)},
            {"load_scale", std::to_string(info.mu_high)},
            {"leak", std::to_string(tc.leak)},
            {"gamma", std::to_string(tc.gamma)},
            {"discount", tc.discount},
            {"preset", tc.preset},
            {"lr", std::to_string(tc.lr)},
            {"batch", std::to_string(tc.batch)},
            {"target_every", std::to_string(tc.target_every)},
            {"reward_scale", std::to_string(tc.reward_scale)},
            {"rounds", std::to_string(tc.rounds)},
            {"epsilon", std::to_string(tc.epsilon)},
            {"scenario", cfg.get("scenario_name", "?")},
            {"scenario_hash", cfg.get("scenario_hash", "?")},
            {"train_robots", std::to_string(info.robots)}};
}

// A mean completion time in the training log: "831.2", not std::to_string's "831.200000".
std::string one_decimal(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", v);
    return buf;
}

// The online network (the Fig. 7 state in, one Q-value per action out: 2(k+1)),
// initialised from the trainer's stream, and its Double DQN learner.
AdamConfig adam_of(const TrainConfig& tc) {
    AdamConfig adam;
    adam.lr = static_cast<float>(tc.lr);
    return adam;
}

DoubleDqn make_learner(const TrainConfig& tc, const Fig7Encoder& enc, int k, Rng& rng) {
    std::vector<int> sizes{enc.size()};
    sizes.insert(sizes.end(), tc.hidden.begin(), tc.hidden.end());
    sizes.push_back(tc.value ? 1 : 2 * (k + 1));
    Mlp net(sizes, tc.leak);
    net.init(rng);
    return DoubleDqn(std::move(net), adam_of(tc), tc.target_every);
}

Batch make_batch(int state_size, int n) {
    Batch batch;
    batch.s.resize(state_size, n);
    batch.s2.resize(state_size, n);
    batch.a.resize(static_cast<std::size_t>(n));
    batch.r.resize(static_cast<std::size_t>(n));
    batch.disc.resize(static_cast<std::size_t>(n));
    batch.demo.resize(static_cast<std::size_t>(n));
    return batch;
}

// The network the trainer starts from: init=MODEL's (fine-tuning: policy iteration, Fig. 8), whose
// kind (Q or value) and k must be this training's; its layers replace `hidden`.
Model load_parent(const TrainConfig& tc, const ScenarioInfo& info) {
    if (tc.init.find_first_of("\n\r") != std::string::npos)
        throw std::invalid_argument("policy option dqn.init: a file name without line breaks");
    Model parent;
    try {
        parent = load_model(tc.init);
    } catch (const std::runtime_error& e) {
        throw std::invalid_argument("policy option dqn.init = " + tc.init + ": " + e.what());
    }
    const auto what = [](bool value) { return value ? "a value network" : "a Q-network"; };
    if (parent.is_value() != tc.value)
        throw std::invalid_argument("policy option dqn.init = " + tc.init + ": is " +
                                    what(parent.is_value()) + ", this training makes " +
                                    what(tc.value));
    if (parent.k() != info.reach)
        throw std::invalid_argument("policy option dqn.init = " + tc.init +
                                    ": trained for k = " + std::to_string(parent.k()) +
                                    ", this scenario has k = " + std::to_string(info.reach));
    // The state divides loads by the load scale: the parent's must be this scenario's mu_h.
    if (std::abs(parent.load_scale() - info.mu_high) > 1e-6 * std::max(1.0, info.mu_high))
        throw std::invalid_argument("policy option dqn.init = " + tc.init + ": load scale " +
                                    one_decimal(parent.load_scale()) +
                                    ", this scenario has mu_h = " + one_decimal(info.mu_high));
    return parent;
}

// Keeps the best network by mean completion on the host's held-out training-evaluation runs
// (never evaluation runs): the parent's first when there is one, so a round never ends worse
// on them than it began.
class Selection {
public:
    Selection(TrainerHost& host, const TrainConfig& tc) : host_(host), tc_(tc) {}
    void consider(const Model& as, const Mlp& net, const std::string& label) {
        if (tc_.eval_runs <= 0 || tc_.value) return;
        Model m = as;
        m.net = net;
        DqnPolicy greedy_net(m, 0.0);
        const CollectStats e = host_.evaluate(greedy_net, tc_.eval_runs);
        const double score = e.runs_not_ok ? INFINITY : e.mean_completion;
        host_.log(label + ": mean completion " + one_decimal(e.mean_completion) + " on " +
                  std::to_string(tc_.eval_runs) + " training-eval runs" +
                  (e.runs_not_ok ? " (some runs did not finish)" : ""));
        if (score < best_) {
            best_ = score;
            theta_ = net.theta();
            label_ = label;
        }
    }
    // The best network's parameters into `net` (unchanged when nothing was scored).
    void apply(Mlp& net) const {
        if (theta_.size()) net.theta() = theta_;
    }
    const std::string& label() const noexcept { return label_; }
    // Forgets every network scored so far (a policy-iteration round starts its own selection).
    void restart() {
        best_ = INFINITY;
        theta_.resize(0);
        label_ = "last";
    }

private:
    TrainerHost& host_;
    const TrainConfig& tc_;
    double best_ = INFINITY;
    Vec theta_;
    std::string label_ = "last";
};

// Collects `n` tuples with `behaviour` into the replay and logs what was collected.
std::size_t collect_into(TrainerHost& host, Policy& behaviour, const Fig7Encoder& enc,
                         std::size_t n, const TrainConfig& tc, Replay& replay,
                         const std::string& what, bool demo = false) {
    std::vector<Transition> fresh;
    const CollectStats c = host.collect(behaviour, enc, n, tc.gamma, fresh);
    const std::size_t got = fresh.size();
    host.log("collected " + std::to_string(got) + " " + what + " tuples from " +
             std::to_string(c.runs) + " training runs (" + what + " mean " +
             one_decimal(c.mean_completion) + " steps, " + std::to_string(c.runs_not_ok) +
             " runs not finished)");
    replay.add(n_step(std::move(fresh), tc, demo));
    return got;
}

// What a policy-iteration round works on (improve=N): the trainer's state at the end of training.
struct Learning {
    DoubleDqn& learner;
    Model& model;
    Replay& replay;
    Selection& selection;
    Rng& rng;
    Batch& batch;
    std::size_t& tuples;
    std::int64_t& done;
    double& loss;
};

// improve_rollout's "K=V K=V" as the rollout's options, over the DQN model at `model_path`.
PolicyConfig improve_rollout_config(const TrainConfig& tc, const std::string& model_path) {
    PolicyConfig c;
    std::size_t at = 0;
    const std::string& s = tc.improve_rollout;
    for (const char ch : s)
        if (static_cast<unsigned char>(ch) < 0x20)
            throw std::invalid_argument(
                "policy option dqn.improve_rollout: K=V items separated by spaces, no control "
                "characters");
    while (at < s.size()) {
        const std::size_t end = std::min(s.find(' ', at), s.size());
        const std::string item = s.substr(at, end - at);
        at = end + 1;
        if (item.empty()) continue;
        const std::size_t eq = item.find('=');
        if (eq == std::string::npos || eq == 0)
            throw std::invalid_argument("policy option dqn.improve_rollout = " + s +
                                        ": K=V items separated by spaces");
        const std::string key = item.substr(0, eq);
        if (key == "base" || key == "model")
            throw std::invalid_argument("policy option dqn.improve_rollout: " + key +
                                        " is set by the trainer (the network being improved)");
        c.values[key] = item.substr(eq + 1);
    }
    std::error_code ec;  // a value network is read at the first run: check it is there now
    if (c.has("value") && !std::filesystem::is_regular_file(c.get("value"), ec))
        throw std::invalid_argument("policy option dqn.improve_rollout: value = " + c.get("value") +
                                    ": cannot open (a value network file)");
    c.values["base"] = "dqn";
    c.values["model"] = model_path;
    return c;
}

// The training phases: offline updates on the replay, then `rounds` epsilon-greedy rounds, each
// followed by model selection; `total` updates in all, from l.done on. Labels start `prefix`.
void run_phases(TrainerHost& host, const TrainConfig& tc, const Fig7Encoder& enc, Learning& l,
                std::int64_t total, const std::string& prefix) {
    const int phases = tc.rounds + 1;
    const std::int64_t start = l.done, end = start + total;
    for (int phase = 0; phase < phases; ++phase) {
        const std::string label =
            prefix + (phase == 0 ? "offline" : "round " + std::to_string(phase));
        if (phase > 0) {
            l.model.net = l.learner.policy();
            DqnPolicy behaviour(l.model, tc.epsilon);
            l.tuples += collect_into(host, behaviour, enc, tc.round_tuples, tc, l.replay,
                                     label + " epsilon-greedy");
        }
        const std::int64_t upto = start + total * (phase + 1) / phases;
        for (; l.done < upto; ++l.done) {
            fill_batch(l.replay, tc, l.rng, l.batch);
            const float loss = l.learner.update(l.batch);
            if (!std::isfinite(loss))  // diverged: every later update and the model are NaN
                throw std::runtime_error("the training diverged: the loss of update " +
                                         std::to_string(l.done + 1) + " of " + std::to_string(end) +
                                         " is " + (std::isnan(loss) ? "nan" : "inf") +
                                         " (a smaller lr?); no model written");
            l.loss = l.done == 0 ? loss : 0.99 * l.loss + 0.01 * loss;
            if (l.done % 256 == 0 || l.done + 1 == end) host.progress(l.done + 1, end, l.loss);
        }
        l.selection.consider(l.model, l.learner.policy(), label);
    }
}

// The rollout of the improve rounds over the model at `scratch` (its options checked when it is
// made; the model is read at its first run).
PolicyPtr improve_rollout(TrainerHost& host, const TrainConfig& tc, const std::string& scratch) {
    try {
        return host.create_policy("rollout", improve_rollout_config(tc, scratch));
    } catch (const std::exception& e) {
        throw std::invalid_argument("policy option dqn.improve_rollout = " + tc.improve_rollout +
                                    ": " + e.what());
    }
}

// One policy-iteration round (Fig. 8) at the end of training, as scripts/policy_iteration.sh
// runs it: from the best network so far (a fresh optimiser and target), the rollout over it
// collects demonstrations, mixed with the network's own epsilon-greedy tuples in a new replay;
// the phases run again with the margin loss on the demonstrations, and selection, which scores
// the starting network first, keeps the best.
void improve_round(TrainerHost& host, const TrainConfig& tc, const Fig7Encoder& enc, Learning& l,
                   const std::string& scratch, int round) {
    l.selection.apply(l.learner.policy());
    l.model.net = l.learner.policy();
    save_model(l.model, scratch);
    PolicyPtr rollout = improve_rollout(host, tc, scratch);
    const std::string label = "improve " + std::to_string(round) + " ";
    l.learner = DoubleDqn(l.model.net, adam_of(tc), tc.target_every);
    l.replay = Replay(tc.buffer);
    l.tuples += collect_into(host, *rollout, enc, tc.tuples, tc, l.replay, label + "rollout", true);
    DqnPolicy own(l.model, tc.epsilon);
    l.tuples += collect_into(host, own, enc, tc.tuples, tc, l.replay, label + "own");
    l.selection.restart();
    l.selection.consider(l.model, l.model.net, label + "start");
    l.batch.margin = static_cast<float>(tc.margin > 0 ? tc.margin : 1.0);
    run_phases(host, tc, enc, l, tc.improve_updates, label);
    l.batch.margin = 0;
}

void finish_header(Model& model, const TrainConfig& tc, std::size_t tuples, double loss,
                   const std::string& kept) {
    model.header["tuples"] = std::to_string(tuples);
    model.header["updates"] = std::to_string(tc.updates);
    model.header["final_loss"] = std::to_string(loss);
    model.header["format_version"] = std::to_string(kModelFormat);
    model.header["layers"] = layers_text(model.net.sizes());
    if (!tc.init.empty()) model.header["kept"] = kept;  // which network selection kept
}

int train_impl(TrainerHost& host, const PolicyConfig& cfg, const std::string& out_path) {
    TrainConfig tc = config_from(cfg);
    if (tc.margin > 0 && !cfg.has("from") && tc.improve == 0)
        throw std::invalid_argument(
            "policy option dqn.margin: needs demonstrations, i.e. --from-policy P (policy "
            "iteration) or improve > 0");
    if (tc.improve > 0 && std::atoi(cfg.get(kHostApiKey, "1").c_str()) < 2) {
        if (cfg.has("improve"))
            throw std::invalid_argument(
                "policy option dqn.improve: this host cannot create the rollout (an older "
                "seqalloc); give improve=0");
        host.log("this host cannot create the rollout (an older seqalloc): no improve round");
        tc.improve = 0;  // the preset's default, not asked for
    }
    if (tc.improve > 0)  // before any training: the rollout's options are good
        (void)improve_rollout(host, tc, out_path + ".improve");
    const ScenarioInfo& info = host.scenario();
    Fig7Encoder enc(info.reach, info.mu_high);
    Rng rng = host.training_rng();
    DoubleDqn learner = make_learner(tc, enc, info.reach, rng);
    Model model;
    model.header = model_header(tc, info, cfg);
    if (tc.nstep != 1) model.header["nstep"] = std::to_string(tc.nstep);  // paper files unchanged
    if (tc.margin > 0) model.header["margin"] = std::to_string(tc.margin);
    std::optional<Model> parent;
    if (!tc.init.empty()) {
        parent = load_parent(tc, info);
        learner = DoubleDqn(parent->net, adam_of(tc), tc.target_every);
        model.header["init"] = tc.init;
        model.header["leak"] = parent->header.at("leak");  // the parent's network, its slope
        if (cfg.has("init_sha256")) model.header["parent_sha256"] = cfg.get("init_sha256");
    }

    Replay replay(tc.buffer);
    std::size_t tuples = collect_into(host, host.baseline(), enc, tc.tuples, tc, replay,
                                      cfg.has("from") ? cfg.get("from") : "greedy",
                                      cfg.has("from") && tc.margin > 0);
    if (parent && tc.parent_tuples > 0 && !tc.value) {  // the parent's own, mixed with the new
        DqnPolicy old(*parent, tc.epsilon);
        tuples += collect_into(host, old, enc, tc.parent_tuples, tc, replay, "parent");
    }
    Selection selection(host, tc);
    if (parent) selection.consider(model, parent->net, "parent (init)");

    Batch batch = make_batch(enc.size(), tc.batch);
    batch.margin = tc.value ? 0.0f : static_cast<float>(tc.margin);
    std::int64_t done = 0;
    double loss_avg = 0;
    Learning l{learner, model, replay, selection, rng, batch, tuples, done, loss_avg};
    run_phases(host, tc, enc, l, tc.updates, "");
    if (tc.improve > 0) {
        struct Scratch {  // the rollout's base model, removed however the rounds end
            std::string path;
            ~Scratch() { std::remove(path.c_str()); }
        } scratch{out_path + ".improve"};
        for (int r = 1; r <= tc.improve; ++r) improve_round(host, tc, enc, l, scratch.path, r);
        model.header["improve"] = std::to_string(tc.improve);
        model.header["improve_updates"] = std::to_string(tc.improve_updates);
        model.header["improve_rollout"] = tc.improve_rollout;
    }
    selection.apply(learner.policy());
    model.net = learner.policy();
    for (const float w : model.net.theta())  // the last update's step may overflow the weights
        if (!std::isfinite(w))
            throw std::runtime_error("the training diverged: the weights after update " +
                                     std::to_string(done) +
                                     " are not finite (a smaller lr?); no model written");
    finish_header(model, tc, tuples, loss_avg, selection.label());
    save_model(model, out_path);
    host.model_info(model.header_text());
    return 0;
}

int train_entry(TrainerHost* host, const PolicyConfig* config, const char* out_path, char* err,
                std::size_t err_len) noexcept {
    auto fail = [&](const char* what, int code) {
        report_error(err, err_len, what);
        return code;
    };
    try {
        return train_impl(*host, *config, out_path);
    } catch (const std::invalid_argument& e) {
        return fail(e.what(), 2);
    } catch (const std::exception& e) {
        return fail(e.what(), 1);
    } catch (...) {
        return fail("unknown exception", 1);
    }
}

const seqalloc_trainer_v1 kTrainer = {SEQALLOC_TRAINER_API_VERSION, sizeof(seqalloc_trainer_v1),
                                      &train_entry};

}  // namespace

const seqalloc_trainer_v1* trainer() {
    return &kTrainer;
}

}  // namespace seqalloc::dqn
