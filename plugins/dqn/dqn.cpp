// plugins/dqn — the DQN policy of §IV-A/§IV-C/§IV-D and its offline trainer (docs/dqn.md).
//
//   seqalloc train --policy dqn --scenario scenarios/case1.ini --out case1.dqn
//   seqalloc run   --policy dqn --model case1.dqn --scenario scenarios/case1.ini --robots 7
//
// Execution: each free robot, rear first, encodes its Fig. 7 state, evaluates the
// network once and proposes all 2(k+1) actions by decreasing Q (the order of the
// softmax pi(a|s) of eq. 11). The engine takes the first valid one, so a task already
// claimed earlier in the round is skipped for the next action on the list.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <seqalloc/policy.hpp>
#include <seqalloc/trainer.hpp>
#include <stdexcept>

#include "encoder.hpp"
#include "model.hpp"

namespace seqalloc::dqn {
namespace {

class DqnPolicy final : public Policy {
public:
    explicit DqnPolicy(const PolicyConfig& cfg) {
        if (!cfg.has("model"))
            throw std::invalid_argument("the dqn policy needs a model: --model FILE (train one with seqalloc train --policy dqn)");
        model_ = load_model(cfg.get("model"));
        what_ = "model " + cfg.get("model");
        epsilon_ = cfg.get_double("epsilon", 0.0);
        setup();
    }
    DqnPolicy(Model m, double epsilon) : model_(std::move(m)), what_("model"), epsilon_(epsilon) { setup(); }

    void begin_run(const RunContext& ctx) override {
        if (ctx.scenario && ctx.scenario->reach != enc_.k())
            throw std::invalid_argument(what_ + " was trained for k = l_wc/l_seg = " + std::to_string(enc_.k()) +
                                        ", this scenario has k = " + std::to_string(ctx.scenario->reach));
        rng_ = ctx.rng;
    }

    void rank(const Observation& obs, ActionList& out) override {
        enc_.encode(obs, x_.data());
        const Vec& q = model_.net.forward1(x_);
        const int n = static_cast<int>(q.size());
        std::iota(order_.begin(), order_.begin() + n, 0);
        if (epsilon_ > 0 && rng_.uniform() < epsilon_) {
            // Exploration (training only): a uniformly random order.
            for (int i = n - 1; i > 0; --i)
                std::swap(order_[static_cast<std::size_t>(i)], order_[rng_.below(static_cast<std::uint64_t>(i) + 1)]);
        } else {
            std::stable_sort(order_.begin(), order_.begin() + n, [&q](int a, int b) { return q(a) > q(b); });
        }
        // End of the pipeline (docs/dqn.md): a move past the last segment stops at the last
        // segment, so "go forward" keeps its meaning where fewer than k segments remain.
        const int room = obs.segments() - obs.position();
        for (int i = 0; i < n; ++i) {
            Action a = Action::from_index(order_[static_cast<std::size_t>(i)]);
            if (a.forward > room) a.forward = room;
            // (0, 0) "stay without a task" is not an action of its own in §IV-C (relaying is
            // implied by connectivity); when nothing else is valid the engine holds anyway.
            if (a.forward == 0 && !a.take_task) continue;
            if (std::find(out.begin(), out.end(), a) == out.end()) out.push_back(a);
        }
    }

    Model& model() noexcept { return model_; }

private:
    void setup() {
        enc_ = Fig7Encoder(model_.k(), model_.load_scale());
        x_ = Vec::Zero(enc_.size());
        if (model_.net.outputs() > static_cast<int>(order_.size()))
            throw std::invalid_argument(what_ + ": too many actions");
    }

    Model model_;
    std::string what_;
    double epsilon_ = 0;
    Fig7Encoder enc_{4, 25.0};
    Vec x_;
    std::array<int, 256> order_{};
    Rng rng_;
};

// ---------------------------------------------------------------- training

struct TrainConfig {
    std::string preset;
    std::size_t tuples = 10000;      // greedy tuples (§IV-D: 10,000)
    std::int64_t updates = 20000;    // minibatch updates in all
    int batch = 64;
    double gamma = 0.25;             // §IV-D
    std::string discount = "decision";  // decision: y = R + gamma Q'; smdp: y = R_disc + gamma^tau Q'
    double lr = 1e-3;
    int target_every = 10;           // §IV-D
    double reward_scale = 0.1;
    std::size_t buffer = 1000000;    // replay capacity (oldest tuples dropped first)
    int rounds = 0;                  // epsilon-greedy collection rounds with the current network
    std::size_t round_tuples = 10000;
    double epsilon = 0.1;
    int eval_runs = 0;               // >0: keep the best network by mean completion on training-eval runs
    std::vector<int> hidden{128, 64, 32, 32};
    float leak = 0.01f;
};

std::vector<int> parse_hidden(const std::string& s) {
    std::vector<int> out;
    std::size_t at = 0;
    while (at <= s.size()) {
        const auto comma = s.find(',', at);
        const std::string item = s.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
        const int v = std::stoi(item);
        if (v <= 0) throw std::invalid_argument("hidden: layer sizes must be positive");
        out.push_back(v);
        if (comma == std::string::npos) break;
        at = comma + 1;
    }
    return out;
}

TrainConfig config_from(const PolicyConfig& c) {
    TrainConfig t;
    t.preset = c.get("preset", "paper");
    if (t.preset == "paper") {
        // §IV-D as written: 10,000 greedy tuples, offline training only.
    } else if (t.preset == "iterated") {
        // Offline greedy tuples, then epsilon-greedy rounds with the current network.
        t.rounds = 6;
        t.round_tuples = 10000;
        t.updates = 40000;
        t.eval_runs = 10;
    } else {
        throw std::invalid_argument("preset '" + t.preset + "': known presets are paper, iterated");
    }
    auto count = [&c](const char* key, double fallback, double lo, double hi) {
        const double v = c.get_double(key, fallback);
        if (!(v >= lo && v <= hi) || v != std::floor(v))
            throw std::invalid_argument(std::string(key) + " must be a whole number in [" + std::to_string(static_cast<long long>(lo)) +
                                        ", " + std::to_string(static_cast<long long>(hi)) + "]");
        return v;
    };
    t.tuples = static_cast<std::size_t>(count("experiences", static_cast<double>(t.tuples), 1, 1e8));
    t.updates = static_cast<std::int64_t>(count("updates", static_cast<double>(t.updates), 0, 1e9));
    t.batch = static_cast<int>(count("batch", t.batch, 1, 65536));
    t.target_every = static_cast<int>(count("target_every", t.target_every, 1, 1e9));
    t.rounds = static_cast<int>(count("rounds", t.rounds, 0, 1000));
    t.round_tuples = static_cast<std::size_t>(count("round_tuples", static_cast<double>(t.round_tuples), 1, 1e8));
    t.buffer = static_cast<std::size_t>(count("buffer", static_cast<double>(t.buffer), 1, 1e9));
    t.eval_runs = static_cast<int>(count("eval_runs", t.eval_runs, 0, 100000));
    t.gamma = c.get_double("gamma", t.gamma);
    t.lr = c.get_double("lr", t.lr);
    t.epsilon = c.get_double("epsilon", t.epsilon);
    t.reward_scale = c.get_double("reward_scale", t.reward_scale);
    t.leak = static_cast<float>(c.get_double("leak", t.leak));
    t.discount = c.get("discount", t.discount);
    if (c.has("hidden")) t.hidden = parse_hidden(c.get("hidden"));
    if (!(t.gamma >= 0 && t.gamma < 1)) throw std::invalid_argument("gamma must be in [0, 1)");
    if (!(t.lr > 0)) throw std::invalid_argument("lr must be positive");
    if (!(t.epsilon >= 0 && t.epsilon <= 1)) throw std::invalid_argument("epsilon must be in [0, 1]");
    if (!(t.leak > 0 && t.leak < 1)) throw std::invalid_argument("leak must be in (0, 1)");
    if (t.discount != "decision" && t.discount != "smdp") throw std::invalid_argument("discount must be decision or smdp");
    return t;
}

// Replay buffer of transitions; minibatches are drawn uniformly with replacement.
class Replay {
public:
    explicit Replay(std::size_t capacity) : cap_(capacity) {}
    void add(std::vector<Transition>&& ts) {
        for (auto& t : ts) {
            if (data_.size() < cap_) {
                data_.push_back(std::move(t));
            } else {
                data_[head_] = std::move(t);
                head_ = (head_ + 1) % cap_;
            }
        }
        ts.clear();
    }
    std::size_t size() const noexcept { return data_.size(); }
    const Transition& at(std::size_t i) const { return data_[i]; }

private:
    std::size_t cap_, head_ = 0;
    std::vector<Transition> data_;
};

void fill_batch(const Replay& replay, const TrainConfig& tc, Rng& rng, Batch& b) {
    const int B = tc.batch;
    const bool smdp = tc.discount == "smdp";
    for (int j = 0; j < B; ++j) {
        const Transition& t = replay.at(rng.below(replay.size()));
        const auto uj = static_cast<std::size_t>(j);
        for (int i = 0; i < b.s.rows(); ++i) {
            b.s(i, j) = t.state[static_cast<std::size_t>(i)];
            b.s2(i, j) = t.next_state[static_cast<std::size_t>(i)];
        }
        b.a[uj] = t.action;
        b.r[uj] = static_cast<float>(tc.reward_scale * (smdp ? t.reward_disc : t.reward));
        b.disc[uj] = t.terminal ? 0.0f : static_cast<float>(smdp ? std::pow(tc.gamma, t.duration) : tc.gamma);
    }
}

int train_impl(TrainerHost& host, const PolicyConfig& cfg, const std::string& out_path) {
    const TrainConfig tc = config_from(cfg);
    const ScenarioInfo& info = host.scenario();
    const int k = info.reach;
    Fig7Encoder enc(k, info.mu_high);
    std::vector<int> sizes{enc.size()};
    sizes.insert(sizes.end(), tc.hidden.begin(), tc.hidden.end());
    sizes.push_back(2 * (k + 1));

    Rng rng = Rng::stream(host.seed(), 0, Purpose::training);
    Mlp net(sizes, tc.leak);
    net.init(rng);
    AdamConfig adam;
    adam.lr = static_cast<float>(tc.lr);
    DoubleDqn learner(std::move(net), adam, tc.target_every);

    Model model;
    model.header = {{"format", "seqalloc-dqn"},
                    {"state", kStateDef},
                    {"actions", kActionDef},
                    {"k", std::to_string(k)},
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
                    {"seed", std::to_string(host.seed())},
                    {"scenario", cfg.get("scenario_name", "?")},
                    {"scenario_hash", cfg.get("scenario_hash", "?")},
                    {"train_robots", std::to_string(info.robots)}};

    Replay replay(tc.buffer);
    std::vector<Transition> fresh;
    std::size_t tuples = 0;
    const CollectStats g = host.collect(host.baseline(), enc, tc.tuples, tc.gamma, fresh);
    tuples += fresh.size();
    host.log("collected " + std::to_string(fresh.size()) + " greedy tuples from " + std::to_string(g.runs) +
             " training runs (greedy mean " + std::to_string(g.mean_completion) + " steps)");
    replay.add(std::move(fresh));

    Batch batch;
    batch.s.resize(enc.size(), tc.batch);
    batch.s2.resize(enc.size(), tc.batch);
    batch.a.resize(static_cast<std::size_t>(tc.batch));
    batch.r.resize(static_cast<std::size_t>(tc.batch));
    batch.disc.resize(static_cast<std::size_t>(tc.batch));

    const int phases = tc.rounds + 1;
    std::int64_t done = 0;
    double loss_avg = 0;
    Vec best_theta;
    double best = INFINITY;
    auto selection = [&](const char* label) {
        if (tc.eval_runs <= 0) return;
        model.net = learner.policy();
        DqnPolicy greedy_net(model, 0.0);
        const CollectStats e = host.evaluate(greedy_net, tc.eval_runs);
        const double score = e.runs_not_ok ? INFINITY : e.mean_completion;
        host.log(std::string(label) + ": mean completion " + std::to_string(e.mean_completion) + " on " +
                 std::to_string(tc.eval_runs) + " training-eval runs" + (e.runs_not_ok ? " (some runs did not finish)" : ""));
        if (score < best) {
            best = score;
            best_theta = learner.policy().theta();
        }
    };
    for (int phase = 0; phase < phases; ++phase) {
        if (phase > 0) {
            model.net = learner.policy();
            DqnPolicy behaviour(model, tc.epsilon);
            const CollectStats c = host.collect(behaviour, enc, tc.round_tuples, tc.gamma, fresh);
            tuples += fresh.size();
            host.log("round " + std::to_string(phase) + ": collected " + std::to_string(fresh.size()) +
                     " epsilon-greedy tuples (behaviour mean " + std::to_string(c.mean_completion) + " steps, " +
                     std::to_string(c.runs_not_ok) + " runs not finished)");
            replay.add(std::move(fresh));
        }
        const std::int64_t upto = tc.updates * (phase + 1) / phases;
        for (; done < upto; ++done) {
            fill_batch(replay, tc, rng, batch);
            const float loss = learner.update(batch);
            loss_avg = done == 0 ? loss : 0.99 * loss_avg + 0.01 * loss;
            if (done % 256 == 0 || done + 1 == tc.updates) host.progress(done + 1, tc.updates, loss_avg);
        }
        selection(phase == 0 ? "offline (greedy tuples)" : ("round " + std::to_string(phase)).c_str());
    }
    if (best_theta.size()) learner.policy().theta() = best_theta;
    model.net = learner.policy();
    model.header["tuples"] = std::to_string(tuples);
    model.header["updates"] = std::to_string(tc.updates);
    model.header["final_loss"] = std::to_string(loss_avg);
    model.header["format_version"] = std::to_string(kModelFormat);
    model.header["layers"] = layers_text(model.net.sizes());
    save_model(model, out_path);
    host.model_info(model.header_text());
    return 0;
}

int train_entry(TrainerHost* host, const PolicyConfig* config, const char* out_path, char* err,
                std::size_t err_len) noexcept {
    auto fail = [&](const char* what, int code) {
        seqalloc::detail::copy_error(err, err_len, what);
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

const seqalloc_trainer_v1 kTrainer = {SEQALLOC_TRAINER_API_VERSION, sizeof(seqalloc_trainer_v1), &train_entry};

}  // namespace
}  // namespace seqalloc::dqn

SEQALLOC_POLICY_PLUGIN_WITH_TRAINER(seqalloc::dqn::DqnPolicy, "dqn", "1.0.0", &seqalloc::dqn::kTrainer)
