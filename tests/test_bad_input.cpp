// Every bad input refused. Each case is one invocation of the CLI (its arguments and the files
// it reads); each must exit 2 with exactly one line on stderr that names the field, print
// nothing on stdout and write nothing: no database, no model, no folder. The scenario and
// communication keys' cases come from the key tables, so a key added to a table is covered
// from then on. docs/bad_input.md holds the table of cases with the messages they give.
#include <SQLiteCpp/SQLiteCpp.h>
#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "core/config/scenario_io.hpp"
#include "model.hpp"  // plugins/dqn: models with numbers that are not finite
#include "results/result_store.hpp"
#include "seqalloc/random.hpp"
#include "spawn.hpp"

using namespace seqalloc;
using namespace std::string_literals;
namespace fs = std::filesystem;

namespace {

// The scratch folders of this process, removed when it ends.
struct Scratch {
    std::vector<fs::path> dirs;
    ~Scratch() {
        std::error_code ec;
        for (const auto& d : dirs) fs::remove_all(d, ec);
    }
} scratch_dirs;
fs::path scratch(const std::string& name) {
    return scratch_dirs.dirs.emplace_back(test::fresh_temp_dir(name));
}

// File contents that stand for something other than text.
const std::string kFolder = "<a folder>";
const std::string kForeignDb = "<an SQLite file of another program>";
const std::string kResultsDb = "<an empty seqalloc results database>";
const std::string kLayout1Db = "<campaign C's runs, stored with stream layout 1 (no streams row)>";
const std::string kFifo = "<a FIFO>";
const std::string kPluginCut = "<the first 3000 bytes of seqalloc_greedy.so>";
const std::string kPluginOtherMachine = "<seqalloc_greedy.so with e_machine = EM_S390>";
const std::string kModelCut = "<the first half of a DQN model file>";
const std::string kModelHuge = "<a 56 kB DQN model whose header gives layers=16,65536,8192,10>";
const std::string kModelHole = "<the DQN model magic, then a hole of 1 GiB>";
bool is_marker(const std::string& content) {
    for (const auto* m : {&kFolder, &kForeignDb, &kResultsDb, &kLayout1Db, &kFifo, &kPluginCut,
                          &kPluginOtherMachine, &kModelCut, &kModelHuge, &kModelHole})
        if (content == *m) return true;
    return false;
}

// A campaign file is this text and the lines of the case (docs/bad_input.md shows it as C).
const std::string kCampaign =
    "[campaign]\npolicy = greedy\nscenario = scenarios/case1.ini\nreplications = 1\n";

struct Case {
    std::vector<std::string> args;  // as the table shows them; defaults() adds the rest
    std::string field;              // the one line on stderr must name it
    std::vector<std::pair<std::string, std::string>> files = {};  // in the case's folder
};

// What each command gets unless the case gives it: a case that is not refused stays cheap
// (one run, a short training) and writes only into out/, which must stay empty.
const std::vector<std::pair<std::string, std::vector<std::string>>> kDefaults = {
    {"run",
     {"--scenario", "scenarios/case1.ini", "--policy", "greedy", "--runs", "1", "--db",
      "out/r.db"}},
    {"train",
     {"--scenario", "scenarios/case1.ini", "--policy", "dqn", "--experiences", "300", "--updates",
      "50", "--out", "out/m.dqn", "--db", "out/t.db", "-q"}},
    {"campaign", {"--db", "out/c.db", "-q"}},
    {"bounds", {"--scenario", "scenarios/case1.ini"}},
    {"optimum",
     {"--scenario", "scenarios/optimum/case1_small.ini", "--segments", "6", "--runs", "1", "--db",
      "out/o.db", "-q"}},
    {"report", {"--out", "out/figures"}},
};

// The defaults go first, so that a flag the case leaves without its value stays last.
std::vector<std::string> with_defaults(const std::vector<std::string>& args) {
    std::vector<std::string> all = {args.at(0)};
    for (const auto& [command, defaults] : kDefaults) {
        if (command != args.at(0)) continue;
        for (std::size_t i = 0; i < defaults.size(); ++i) {
            const bool takes_value = i + 1 < defaults.size() && defaults[i + 1][0] != '-';
            if (std::find(args.begin(), args.end(), defaults[i]) == args.end()) {
                all.push_back(defaults[i]);
                if (takes_value) all.push_back(defaults[i + 1]);
            }
            i += takes_value;
        }
    }
    all.insert(all.end(), args.begin() + 1, args.end());
    return all;
}

Case scenario_file(const std::string& text, const std::string& field) {
    return {{"bounds", "--scenario", "in.ini"}, field, {{"in.ini", text}}};
}
Case campaign_file(const std::string& lines, const std::string& field) {
    return {{"campaign", "in.ini"}, field, {{"in.ini", kCampaign + lines}}};
}

// Outside a row's range, as text: {below, above}.
template <class C>
std::pair<std::string, std::string> outside(const keys::Key<C>& k) {
    if (k.kind == keys::Kind::integer)
        return {std::to_string(k.int_lo - 1), k.int_hi == std::numeric_limits<long long>::max()
                                                  ? std::string("9223372036854775808")
                                                  : std::to_string(k.int_hi + 1)};
    return {keys::num(k.open == keys::Open::lower ? k.lo : k.lo - 1),
            keys::num(k.open == keys::Open::upper ? k.hi : k.hi + 1)};
}

// Forms that are not a number in the one syntax of integers and reals.
const char* const kNotNumbers[] = {"inf",   "nan", "-inf", "1e999", "5x",  "1,5",     "0x1p3",
                                   "+-1",   "1e",  ".",    "NaN",   "1_0", "--1",     "0X10",
                                   "1.5.2", "e3",  "+",    "five",  "1e+", "infinity"};

// The cases of one key table: every key below and above its range, in another syntax, of
// another type, empty; through flags of run, train and bounds and in scenario and campaign files.
template <class C>
void add_key_cases(keys::Table<C> table, std::vector<Case>& out, std::size_t& n) {
    for (const auto& k : table) {
        const std::string key(k.name), flag = "--" + key;
        const char* other = kNotNumbers[n++ % std::size(kNotNumbers)];
        if (k.kind == keys::Kind::integer || k.kind == keys::Kind::real) {
            const auto [below, above] = outside(k);
            out.push_back({{"run", flag, below}, key});
            out.push_back({{"train", flag, above}, key});
            out.push_back({{"bounds", flag, "abc"}, key});
            out.push_back({{"run", flag, ""}, key});
            out.push_back(campaign_file(key + " = 0x10\n", key));
            out.push_back(scenario_file(key + " = " + other + "\n", key));
            out.push_back(scenario_file(key + " = " + above + "\n", key));
            out.push_back(campaign_file(key + " = " + below + "\n", key));
        } else if (k.kind == keys::Kind::choice) {
            std::string first = k.choices().substr(0, k.choices().find(' '));
            for (char& c : first) c = static_cast<char>(std::toupper(c));
            out.push_back({{"run", flag, "bogus"}, key});
            out.push_back({{"bounds", flag, ""}, key});
            out.push_back(scenario_file(key + " = " + first + "\n", key));
            out.push_back(campaign_file(key + " = bogus\n", key));
        } else {
            out.push_back({{"run", flag, ""}, key});
            out.push_back({{"bounds", flag, "tab\there"}, key});
            out.push_back(scenario_file(key + " = a\x01z\n", key));
        }
    }
}

std::string nul(const std::string& before, const std::string& after) {
    return before + std::string(1, '\0') + after;
}

// A policy's integer and real options in every form a scenario key refuses (kNotNumbers), and
// an integer option in the forms of a real ("2.0"), for run, campaign and train (the trainer's and
// the behaviour's): refused with a scenario key's message ("must be an integer in [1, 64]").
void add_policy_number_cases(std::vector<Case>& out) {
    const std::string opt = "--policy-opt";
    for (const char* t : kNotNumbers) {
        out.push_back(
            {{"run", "--policy", "rollout", opt, "candidates="s + t}, "rollout.candidates"});
        out.push_back({{"run", "--policy", "rollout", opt, "gamma="s + t}, "rollout.gamma"});
    }
    for (const char* t : {"2.0", "3.", "1e1", "+2.5", ".5"}) {
        out.push_back({{"run", "--policy", "rollout", opt, "samples="s + t}, "rollout.samples"});
        out.push_back(campaign_file("[r]\npolicy = rollout\nrollout.candidates = "s + t + "\n",
                                    "rollout.candidates"));
        out.push_back({{"train", opt, "batch="s + t}, "dqn.batch"});
        out.push_back({{"train", "--from-policy", "rollout", "--from-opt", "samples="s + t},
                       "rollout.samples"});
    }
}

// The policies' options (dqn, rollout): each refused by the policy's declaration or constructor.
std::vector<Case> policy_cases() {
    const std::string opt = "--policy-opt";
    const std::vector<std::string> dqn = {"run", "--policy", "dqn", "--model", "out/none.dqn"},
                                   rollout = {"run", "--policy", "rollout"};
    const auto plus = [](std::vector<std::string> a, std::initializer_list<std::string> more) {
        a.insert(a.end(), more);
        return a;
    };
    return {
        {plus(dqn, {opt, "epsilon=2"}), "dqn.epsilon"},
        {plus(dqn, {opt, "epsilon=-0.5"}), "dqn.epsilon"},
        {plus(dqn, {opt, "epsilon=abc"}), "dqn.epsilon"},
        {plus(dqn, {opt, "epsilon=inf"}), "dqn.epsilon"},
        {plus(dqn, {opt, "lr=0.1"}), "dqn.lr"},
        {plus(dqn, {opt, "bogus=1"}), "dqn.bogus"},
        {plus(dqn, {}), "none.dqn"},
        {{"run", "--policy", "dqn"}, "model"},
        {plus(rollout, {opt, "samples=0"}), "rollout.samples"},
        {plus(rollout, {opt, "samples=1001"}), "rollout.samples"},
        {plus(rollout, {opt, "samples=2.5"}), "rollout.samples"},
        {plus(rollout, {opt, "candidates=65"}), "rollout.candidates"},
        {plus(rollout, {opt, "gamma=0"}), "rollout.gamma"},
        {plus(rollout, {opt, "horizon=-1"}), "rollout.horizon"},
        {plus(rollout, {opt, "extend=yes"}), "rollout.extend"},
        {plus(rollout, {opt, "score=fast"}), "rollout.score"},
        {plus(rollout, {opt, "preset=slow"}), "rollout.preset"},
        {plus(rollout, {opt, "frob=1"}), "greedy.frob"},
        {plus(rollout, {opt, "base.frob=1"}), "greedy.frob"},
        {plus(rollout, {opt, "base=nosuch"}), "nosuch"},
        {plus(rollout, {opt, "base=rollout"}), "base"},
        {plus(rollout, {opt, "partition=rings"}), "rollout.partition"},
        {plus(rollout, {opt, "partition=groups", opt, "p0=1.5"}), "rollout.p0"},
        {plus(rollout, {opt, "p0=0.5"}), "p0"},
        {plus(rollout, {opt, "sandbox=local", opt, "score=completion"}), "sandbox"},
        {plus(rollout, {opt, "neighbours=1001"}), "rollout.neighbours"},
        {plus(rollout, {opt, "neighbours=4"}), "neighbours"},
        {plus(rollout, {"--base", "dqn", "--model", "out/none.dqn"}), "none.dqn"},
    };
}

// Keys given where they have no effect (the keys::only conditions of the key tables): in the
// defaults (comm = ideal, no failures) no conditional row has one, so each row, at its default
// value, as a flag, in a scenario file and in a campaign, is refused.
template <class C>
void add_ineffective_cases(keys::Table<C> table, std::vector<Case>& out) {
    for (const auto& k : table) {
        if (!k.applies) continue;
        REQUIRE_FALSE(keys::effective(k, C{}));
        const std::string key(k.name), value = keys::default_text(k);
        out.push_back({{"bounds", "--" + key, value}, "--" + key + ": has no effect"});
        out.push_back(scenario_file(key + " = " + value + "\n", key + ": has no effect"));
        out.push_back(campaign_file(key + " = " + value + "\n", key + ": has no effect"));
    }
}

// A DQN model for case 1 (k = 4; a value network with `value`) whose weights, or header, are
// then changed by `edit`.
std::string model_bytes(bool value, void (*edit)(dqn::Model&)) {
    dqn::Model m;
    m.header = {{"state", dqn::kStateDef},
                {"actions", value ? dqn::kValueDef : dqn::kActionDef},
                {"k", "4"},
                {"load_scale", "25"},
                {"leak", "0.01"}};
    m.net = dqn::Mlp({16, 8, value ? 1 : 10}, 0.01f);
    Rng rng(7);
    m.net.init(rng);
    edit(m);
    return dqn::serialize(m);
}

// Conflicting values (one silently won), keys without an effect, names and numbers a campaign
// took that nothing else does, models that are not finite: each was accepted with exit 0.
std::vector<Case> nonsense_cases() {
    const std::string opt = "--policy-opt";
    const auto nan_weight = [](dqn::Model& m) {
        m.net.theta()[3] = std::numeric_limits<float>::quiet_NaN();
    };
    const auto inf_weight = [](dqn::Model& m) {
        m.net.theta()[0] = std::numeric_limits<float>::infinity();
    };
    const auto nan_leak = [](dqn::Model& m) { m.header["leak"] = "nan"; };
    const std::string nan_model = model_bytes(false, nan_weight);
    std::vector<Case> cases = {
        {{"run", "--policy", "dqn", "--model", "a.dqn", opt, "model=b.dqn"}, "--model a.dqn"},
        {{"run", "--policy", "rollout", opt, "samples=2", opt, "samples=3"}, "samples=3"},
        {{"run", "--policy", "rollout", "--base", "greedy", opt, "base=dqn"}, "--base greedy"},
        {{"run", "--policy", "rollout", "--base", "dqn", "--model", "a.dqn", opt,
          "base.model=b.dqn"},
         "base.model and model"},
        {{"train", "--preset", "paper", opt, "preset=value"}, "--preset paper"},
        {{"train", opt, "updates=10"}, "--updates 50"},
        {{"train", "--from-policy", "rollout", "--from-opt", "samples=2", "--from-opt",
          "samples=3"},
         "samples=3"},
        {{"train", "--from-policy", "rollout", "--base-model", "a.dqn", "--from-opt",
          "model=b.dqn"},
         "--base-model a.dqn"},
        campaign_file("[r]\npolicy = rollout\npolicy_opt.samples = 2\nrollout.samples = 3\n",
                      "rollout.samples"),
        {{"run", "--comm", "chain", "--loss_rate", "0.1"}, "--loss_rate"},
        {{"run", "--comm", "ideal", "--loss_model", "bernoulli"}, "--loss_model"},
        {{"run", "--repair", "50"}, "--repair"},
        {{"run", "--comm", "chain", "--delay_dist", "uniform"}, "--delay_dist"},
        {{"run", "--comm", "chain", "--loss_model", "bernoulli", "--loss_rate", "0.1",
          "--gilbert_bad_loss", "0.9"},
         "--gilbert_bad_loss"},
        {{"run", "--comm", "chain", "--slot_time", "1"}, "--slot_time"},
        {{"run", "--comm", "chain", "--step_seconds", "2"}, "--step_seconds"},
        {{"run", "--comm", "chain", "--max_tries", "2"}, "--max_tries"},
        {{"run", "--policy", "rollout", opt, "terminal_of=all"}, "terminal_of"},
        {{"bounds", "--scenario", "in.ini", "--comm", "ideal"},
         "in.ini, line 2: loss_model",
         {{"in.ini", "comm = chain\nloss_model = bernoulli\nloss_rate = 0.1\n"}}},
        campaign_file("comm = chain\nloss_rate = 0.1, 0.2\n", "loss_rate: has no effect"),
        campaign_file("mtbf = 0\nrepair = 10\n[a]\n[b]\nfailures = none\n", "repair"),
        {{"campaign", "in.ini"},
         "scenario = lossy.ini: loss_rate",
         {{"in.ini", "[campaign]\npolicy = greedy\nscenario = lossy.ini\ncomm = chain\n"},
          {"lossy.ini", "loss_rate = 0.1\n"}}},
        campaign_file("[x]\npolicy = ?\n", "policy = ?"),
        campaign_file("[x]\npolicy = greedy??\n", "policy = greedy??"),
        campaign_file("[x]\npolicy = greedy, ?\n", "policy = ?"),
        campaign_file("[x]]\n", "[x]]"),
        campaign_file("[x\xe2\x80\xaey]\n", "section name"),
        campaign_file("[x]\nfirst_run = 4611686018427387904\nreplications = 2\n", "first_run"),
        {{"campaign", "in.ini"},
         "name",
         {{"in.ini", "[campaign]\nname = a\xe2\x80\xaez\npolicy = greedy\n"}}},
        {{"run", "--policy", "dqn", "--model", "nan.dqn"}, "nan.dqn", {{"nan.dqn", nan_model}}},
        {{"run", "--policy", "dqn", "--model", "inf.dqn"},
         "inf.dqn",
         {{"inf.dqn", model_bytes(false, inf_weight)}}},
        {{"run", "--policy", "dqn", "--model", "leak.dqn"},
         "leak = nan",
         {{"leak.dqn", model_bytes(false, nan_leak)}}},
        {{"run", "--policy", "rollout", "--base", "dqn", "--model", "nan.dqn"},
         "nan.dqn",
         {{"nan.dqn", nan_model}}},
    };
    add_ineffective_cases(scenario_table(), cases);
    add_ineffective_cases(comm::comm_keys(), cases);
    return cases;
}

std::vector<Case> run_cases() {
    const std::string opt = "--policy-opt";
    std::vector<Case> cases = {
        {{"optimum", "--time-limit", "0"}, "time-limit"},
        {{"optimum", "--time-limit", "86401"}, "time-limit"},
        {{"optimum", "--time-limit", "abc"}, "time-limit"},
        {{"optimum", "--runs", "0"}, "runs"},
        {{"optimum", "--comm", "chain"}, "comm"},
        {{"optimum", "--mtbf", "100"}, "mtbf"},
        {{"optimum", "--incumbent", "nosuch"}, "incumbent"},
        {{"optimum", "--incumbent", "x;time_limit=1.so"}, "incumbent"},
        {{"bounds", "--run", "-1"}, "run"},
        {{"optimum", "--first-run", "4611686018427387904", "--runs", "2"}, "runs"},
        {{"run", "--first-run", "4611686018427387904", "--runs", "2"}, "runs"},
        {{"bounds", "--run", "3", "--mtbf", "100"}, "run"},
        {{"run", "--runs", "0"}, "runs"},
        {{"run", "--runs", "-1"}, "runs"},
        {{"run", "--runs", "abc"}, "runs"},
        {{"run", "--runs", "1.5"}, "runs"},
        {{"run", "--runs", "1e3"}, "runs"},
        {{"run", "--runs", ""}, "runs"},
        {{"run", "--runs", " 5"}, "runs"},
        {{"run", "--runs", "0x10"}, "runs"},
        {{"run", "--runs", "100000001"}, "runs"},
        {{"run", "--first-run", "-1"}, "first-run"},
        {{"run", "--first-run", "4611686018427387905"}, "first-run"},
        {{"run", "--first-run", "x"}, "first-run"},
        {{"run", "--threads", "0"}, "threads"},
        {{"run", "--threads", "257"}, "threads"},
        {{"run", "--threads", "two"}, "threads"},
        {{"run", "--threads", ""}, "threads"},
        {{"run", "--policy", "nosuch"}, "nosuch"},
        {{"run", "--policy", ""}, "policy ''"},
        {{"run", "--policy", "scenarios"}, "scenarios"},
        {{"run", "--policy", "scenarios/case1.ini"}, "scenarios/case1.ini"},
        {{"run", opt, "bogus=1"}, "greedy.bogus"},
        {{"run", opt, "=1"}, "--policy-opt"},
        {{"run", opt, "nokey"}, "--policy-opt"},
    };
    const std::vector<Case> policies = policy_cases();
    cases.insert(cases.end(), policies.begin(), policies.end());
    const std::vector<Case> rest = {
        {{"run", "--db", ""}, "--db"},
        {{"run", "--db", "out/missing/r.db"}, "--db"},
        {{"run", "--db", "notes.txt/r.db"}, "--db"},
        {{"run", "--db", "out"}, "--db"},
        {{"run", "--db", "notes.txt"}, "--db"},
        {{"run", "--db", "foreign.db"}, "--db"},
        {{"run", "--scenario", "missing.ini"}, "--scenario"},
        {{"run", "--scenario", "dir"}, "--scenario", {{"dir", kFolder}}},
        {{"run", "--scenario", "dir/"}, "--scenario", {{"dir", kFolder}}},
        {{"run", "--scenario", "bin.ini"}, "bin.ini"},
        {{"run", "--frobnicate", "3"}, "frobnicate"},
        {{"run", "--robot", "7"}, "--robot"},
        {{"run", "stray"}, "stray"},
        {{"run", "--runs"}, "runs"},
        {{"run", "--runs", "1", "--runs", "2"}, "runs"},
        {{"run", "--comm_range", "10"}, "comm_range / segment_length"},
        {{"run", "--segment_length", "5"}, "comm_range / segment_length"},
        {{"run", "--comm_range", "12000"}, "comm_range / segment_length"},
        {{"run", "--gilbert_good_loss", "0.6", "--gilbert_bad_loss", "0.5"}, "gilbert_good_loss"},
        {{"run", "--bitrate", "0.5"}, "bitrate"},
        {{"run", "--loss_model", "gilbert", "--loss_rate", "0.01", "--gilbert_good_loss", "0.1"},
         "loss_rate"},
        {{"run", "--loss_model", "gilbert", "--loss_rate", "0.9"}, "burst_length"},
    };
    cases.insert(cases.end(), rest.begin(), rest.end());
    return cases;
}

std::vector<Case> file_cases() {
    const std::string bin =
        "\x7f"
        "ELF\x02\x01\x01\x00\xff\xfe\x01\x02\n\x03"s;
    return {
        scenario_file("robotz = 5\n", "robotz"),
        scenario_file("robots = 3\nrobots = 4\n", "robots"),
        scenario_file("[case]\nrobots = 3\n", "[sections]"),
        scenario_file("robots 5\n", "key = value"),
        scenario_file("= 5\n", "empty key"),
        scenario_file("[\n", "section header"),
        scenario_file("rob\x01ots = 5\n", "rob\\x01ots"),
        scenario_file("robots = 5\xff\n", "robots"),
        scenario_file(nul("robots = 5", "junk\n"), "robots"),
        scenario_file(nul("name = ab", "cd\n"), "name"),
        scenario_file("robots = " + std::string(100000, '9') + "\n", "robots"),
        scenario_file("segments = 1 000\n", "segments"),
        scenario_file("p_leak = 0.5 # comment\np_leak = 0.1\n", "p_leak"),
        scenario_file("comm_range = 13\n", "comm_range / segment_length"),
        {{"bounds", "--scenario", "bin.ini"}, "bin.ini", {{"bin.ini", bin}}},
        {{"bounds", "--scenario", "dir"}, "--scenario dir", {{"dir", kFolder}}},
        {{"bounds", "--scenario", "dir/"}, "--scenario dir/", {{"dir", kFolder}}},
        {{"bounds", "--scenario", "missing.ini"}, "--scenario missing.ini"},
        {{"bounds", "--scenario", "/dev/zero"}, "--scenario /dev/zero"},
        {{"bounds", "--json", "extra"}, "extra"},
        {{"bounds", "--robots", "5", "--robots", "6"}, "robots"},
    };
}

std::vector<Case> campaign_cases() {
    return {
        {{"campaign", "missing.ini"}, "campaign file missing.ini"},
        {{"campaign", "dir"}, "campaign file dir", {{"dir", kFolder}}},
        {{"campaign", "bin.ini"}, "bin.ini", {{"bin.ini", "\x01\x02\xff\xfe\n\x00\x00"s}}},
        {{"campaign"}, "FILE"},
        {{"campaign", "a.ini", "b.ini"}, "b.ini"},
        campaign_file(nul("seed = 1", "2\n"), "seed"),
        campaign_file("frobnicate = 1\n", "frobnicate"),
        campaign_file("robots = 3\nrobots = 4\n", "robots"),
        campaign_file("[x]\nrobots = 3\n[x]\nrobots = 4\n", "[x]"),
        campaign_file("replications = 2\n", "replications"),
        {{"campaign", "in.ini"},
         "replications",
         {{"in.ini",
           "[campaign]\npolicy = greedy\n"
           "replications = 0\n"}}},
        {{"campaign", "in.ini"},
         "replications",
         {{"in.ini",
           "[campaign]\npolicy = greedy\n"
           "replications = 100000001\n"}}},
        {{"campaign", "in.ini"},
         "replications",
         {{"in.ini",
           "[campaign]\npolicy = greedy\n"
           "replications = many\n"}}},
        {{"campaign", "in.ini"},
         "replications",
         {{"in.ini",
           "[campaign]\npolicy = greedy\n"
           "replications =\n"}}},
        campaign_file("first_run = -1\n", "first_run"),
        campaign_file("first_run = 1e3\n", "first_run"),
        {{"campaign", "in.ini"}, "policy", {{"in.ini", "[campaign]\nscenario = scenarios/x\n"}}},
        campaign_file("name = a/b\n", "name"),
        campaign_file("name = a b\n", "name"),
        campaign_file("[x]\nname = y\n", "name"),
        campaign_file("train = m.bin\n", "train"),
        campaign_file("train = : --policy dqn\n", "train"),
        campaign_file("train = m.bin: --policy dqn --out x.bin\n", "--out"),
        campaign_file("train = m.bin: --policy dqn --db x.db\n", "--db"),
        campaign_file("train = m.bin: --policy dqn; m.bin: --policy dqn\n", "m.bin"),
        campaign_file("[x]\ntrain = m.bin: --policy dqn\n", "train"),
        {{"campaign", "in.ini", "--mpi", "--train-missing"},
         "--train-missing",
         {{"in.ini", kCampaign}}},
        {{"campaign", "in.ini", "--train-missing"},
         "nosuch",
         {{"in.ini", kCampaign +
                         "train = none.bin: --policy dqn --experiences 300 --updates 50\n"
                         "[d]\npolicy = dqn?\ndqn.model = none.bin\n[e]\npolicy = nosuch\n"}}},
        {{"campaign", "in.ini", "--train-missing"},
         "--train-missing",
         {{"in.ini", kCampaign + "[d]\npolicy = dqn?\ndqn.model = none.bin\n"}}},
        campaign_file("[x]\npolicy = nosuch\n", "nosuch"),
        campaign_file("greedy.foo = 1\n", "greedy.foo"),
        campaign_file("[r]\npolicy = rollout\nrollout.samples = 0\n", "rollout.samples"),
        campaign_file("[r]\npolicy = rollout\nrollout.extend = maybe\n", "rollout.extend"),
        campaign_file("policy_opt.bogus = 1\n", "greedy.bogus"),
        campaign_file("robots = 5..3\n", "robots"),
        campaign_file("robots = 2..2000000\n", "robots"),
        campaign_file("robots = 3,,4\n", "robots"),
        campaign_file("robots =\n", "robots"),
        campaign_file("robots = 2..4096\nseed = 0..9999\n", "runs"),
        {{"campaign", "in.ini"},
         "scenario = dir",
         {{"in.ini", kCampaign + "[x]\nscenario = dir\n"}, {"dir", kFolder}}},
        campaign_file("[x]\nscenario = missing.ini\n", "scenario = missing.ini"),
        campaign_file("scenario_name = a\x01z\n", "name"),
        campaign_file("comm_range = 13\n", "comm_range / segment_length"),
        campaign_file("rob\xffots = 5\n", "rob\\xffots"),
        {{"campaign", "in.ini", "--shard", "2/2"}, "--shard", {{"in.ini", kCampaign}}},
        {{"campaign", "in.ini", "--shard", "1/0"}, "--shard", {{"in.ini", kCampaign}}},
        {{"campaign", "in.ini", "--shard", "x"}, "--shard", {{"in.ini", kCampaign}}},
        {{"campaign", "in.ini", "--shard", ""}, "--shard", {{"in.ini", kCampaign}}},
        {{"campaign", "in.ini", "--threads", "0"}, "threads", {{"in.ini", kCampaign}}},
        {{"campaign", "in.ini", "--db", ""}, "--db", {{"in.ini", kCampaign}}},
        {{"campaign", "in.ini", "--db", "out/missing/c.db"}, "--db", {{"in.ini", kCampaign}}},
        {{"campaign", "in.ini", "--db", "foreign.db"}, "--db", {{"in.ini", kCampaign}}},
        {{"campaign", "in.ini", "--db", "out/missing/c.db", "--dry-run"},
         "--db",
         {{"in.ini", kCampaign}}},
        {{"campaign", "in.ini", "--mpi", "--threads", "-2"}, "threads", {{"in.ini", kCampaign}}},
        {{"campaign", "in.ini", "--db", "old.db"},
         "stream layout 1",
         {{"in.ini", kCampaign}, {"old.db", kLayout1Db}}},
        {{"campaign", "in.ini", "--db", "old.db", "--dry-run"},
         "stream layout 1",
         {{"in.ini", kCampaign}, {"old.db", kLayout1Db}}},
    };
}

// campaign --slurm-array: its options, and what it refuses beside them. Nothing is written (the
// scripts' folder, out/c.slurm by default, is not made).
std::vector<Case> slurm_cases() {
    const std::vector<std::pair<std::vector<std::string>, std::string>> bad = {
        {{"--slurm-array", "0"}, "slurm-array"},
        {{"--slurm-array", "1001"}, "slurm-array"},
        {{"--slurm-array", "x"}, "slurm-array"},
        {{"--slurm-array", "2", "--cpus", "0"}, "cpus"},
        {{"--slurm-array", "2", "--cpus", "257"}, "cpus"},
        {{"--slurm-array", "2", "--partition", "a b"}, "--partition"},
        {{"--slurm-array", "2", "--partition", "$(reboot)"}, "--partition"},
        {{"--slurm-array", "2", "--partition", ""}, "--partition"},
        {{"--slurm-array", "2", "--time", "1h"}, "--time"},
        {{"--slurm-array", "2", "--time", "10:00\n#SBATCH --x"}, "--time"},
        {{"--slurm-array", "2", "--mpi"}, "--mpi"},
        {{"--slurm-array", "2", "--dry-run"}, "--dry-run"},
        {{"--slurm-array", "2", "--shard", "1/2"}, "--shard"},
        {{"--slurm-array", "2", "--slurm-out", "out/a%j"}, "--slurm-out"},
        {{"--slurm-array", "2", "--slurm-out", "in.ini"}, "--slurm-out"},
        {{"--slurm-array", "2", "--slurm-out", "out/missing/s"}, "--slurm-out"},
        {{"--slurm-array", "2", "--db", "out/missing/c.db"}, "--db"},
    };
    std::vector<Case> out;
    for (const auto& [args, field] : bad) {
        Case c{{"campaign", "in.ini"}, field, {{"in.ini", kCampaign}}};
        c.args.insert(c.args.end(), args.begin(), args.end());
        out.push_back(c);
    }
    // Its options without it.
    for (const char* key : {"--partition", "--cpus", "--time", "--slurm-out"})
        out.push_back({{"campaign", "in.ini", key, "1"}, key, {{"in.ini", kCampaign}}});
    // The campaign file is checked as a run would check it, before any script is written.
    Case file = campaign_file("frobnicate = 1\n", "frobnicate");
    file.args.insert(file.args.end(), {"--slurm-array", "2"});
    out.push_back(file);
    return out;
}

std::vector<Case> other_cases() {
    const std::string opt = "--policy-opt";
    return {
        {{"train", "--out", ""}, "--out"},
        {{"train", "--out", "out"}, "--out"},
        {{"train", "--out", "out/missing/m.dqn"}, "--out"},
        {{"train", "--out", "notes.txt/m.dqn"}, "--out"},
        {{"train", "--experiences", "0"}, "experiences"},
        {{"train", "--experiences", "abc"}, "experiences"},
        {{"train", "--updates", "-1"}, "updates"},
        {{"train", "--policy", "greedy"}, "--policy greedy"},
        {{"train", opt, "lr=0"}, "dqn.lr"},
        {{"train", opt, "gamma=1"}, "dqn.gamma"},
        {{"train", opt, "batch=0"}, "dqn.batch"},
        {{"train", opt, "discount=sometimes"}, "dqn.discount"},
        {{"train", opt, "hidden=abc"}, "dqn.hidden"},
        {{"train", opt, "hidden=0"}, "dqn.hidden"},
        {{"train", opt, "hidden=99999999999"}, "dqn.hidden"},
        {{"train", opt, "hidden=64,,64"}, "dqn.hidden"},
        {{"train", "--preset", "bogus"}, "dqn.preset"},
        {{"train", "--from-policy", "nosuch"}, "nosuch"},
        {{"train", "--base-model", "out/none.dqn"}, "--base-model"},
        {{"train", "--from-policy", "rollout", "--from-opt", "samples=0"}, "rollout.samples"},
        {{"train", "--db", "out/missing/t.db"}, "--db"},
        {{"train", "--db", ""}, "--db"},
        {{"train", "--db", "notes.txt"}, "--db"},
        {{"export", "--db", "valid.db", "--out", "out/e.csv", "--format", "xml"}, "--format"},
        {{"export", "--db", "missing.db", "--out", "out/e.csv"}, "missing.db"},
        {{"export", "--db", "foreign.db", "--out", "out/e.csv"}, "foreign.db"},
        {{"export", "--db", "valid.db", "--out", "out/missing/e.csv"}, "--out"},
        {{"export", "--db", "valid.db"}, "--out"},
        {{"export", "--db", "valid.db", "--out", "out/e.csv", "--campaign", "nope"}, "--campaign"},
        {{"export", "--db", "valid.db", "--out", "out/e.csv", "--where", "nope = 1"}, "where"},
        {{"export", "--db", "valid.db", "--out", "out/e.csv", "--where", "1; DROP TABLE run"},
         "where"},
        {{"merge"}, "OUT.db"},
        {{"merge", "out/m.db"}, "OUT.db"},
        {{"merge", "", "valid.db"}, "OUT.db"},
        {{"merge", "out/missing/m.db", "valid.db"}, "OUT.db"},
        {{"merge", "out/m.db", "missing.db"}, "missing.db"},
        {{"merge", "out/m.db", "dir"}, "dir", {{"dir", kFolder}}},
        {{"merge", "out/m.db", "notes.txt"}, "notes.txt"},
        {{"merge", "out/m.db", "foreign.db"}, "foreign.db"},
        {{"merge", "valid.db", "valid.db"}, "valid.db"},
        {{"merge", "foreign.db", "valid.db"}, "foreign.db"},
        {{"merge", "out/m.db", "valid.db", "--frob"}, "frob"},
        {{"report"}, "--db"},
        {{"report", "--db", ""}, "--db"},
        {{"report", "--db", "missing.db"}, "--db"},
        {{"report", "--db", "dir"}, "--db", {{"dir", kFolder}}},
        {{"report", "--db", "notes.txt"}, "notes.txt"},
        {{"report", "--db", "foreign.db"}, "foreign.db"},
        {{"report", "--db", "valid.db", "--bogus"}, "bogus"},
        {{"keys", "--bogus"}, "bogus"},
        {{"keys", "stray"}, "stray"},
        {{"keys", "--scenario", "x.ini"}, "x.ini"},
        {{"policies", "--policy", "nosuch"}, "nosuch"},
        {{"policies", "--policy", ""}, "policy ''"},
        {{"policies", "--policy", "dir"}, "dir", {{"dir", kFolder}}},
        {{"policies", "--policy", "notes.txt"}, "notes.txt"},
        {{"policies", "--bogus"}, "bogus"},
        {{"policies", "stray"}, "stray"},
        {{"nosuch-command"}, "nosuch-command"},
    };
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
    if (from.empty()) return s;
    for (auto at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
        s.replace(at, from.size(), to);
    return s;
}

// Every input path of every command as something other than the file it must be: a FIFO
// (which blocked the command forever), a folder, a missing file (where the path is not also
// an output that may be created) and, for plugins and models, a truncated file (a plugin cut
// short crashed with SIGBUS). `@` in a slot's arguments (or campaign lines) is the path.
struct Slot {
    std::vector<std::string> args;
    std::string ext;         // of the path: .ini, .so, .dqn, .db
    std::string lines = "";  // a campaign file's lines after C, with `@`
    bool may_be_missing = true;
};

std::vector<Slot> input_slots() {
    const std::string opt = "--policy-opt";
    return {
        {{"run", "--scenario", "@"}, ".ini"},
        {{"run", "--policy", "@"}, ".so"},
        {{"run", "--policy", "dqn", "--model", "@"}, ".dqn"},
        {{"run", "--policy", "dqn", opt, "model=@"}, ".dqn"},
        {{"run", "--policy", "rollout", opt, "base=@"}, ".so"},
        {{"run", "--policy", "rollout", opt, "value=@"}, ".dqn"},
        {{"run", "--db", "@"}, ".db", "", false},
        {{"train", "--scenario", "@"}, ".ini"},
        {{"train", opt, "init=@"}, ".dqn"},
        {{"train", "--from-policy", "@"}, ".so"},
        {{"train", "--from-policy", "rollout", "--base-model", "@"}, ".dqn"},
        {{"train", "--db", "@"}, ".db", "", false},
        {{"campaign", "@"}, ".ini"},
        {{"campaign", "in.ini"}, ".ini", "[x]\nscenario = @\n"},
        {{"campaign", "in.ini"}, ".so", "[x]\npolicy = @\n"},
        {{"campaign", "in.ini"}, ".dqn", "[x]\npolicy = dqn\ndqn.model = @\n"},
        {{"campaign", "in.ini", "--db", "@"}, ".db", "", false},
        {{"campaign", "in.ini", "--dry-run", "--db", "@"}, ".db", "", false},
        {{"bounds", "--scenario", "@"}, ".ini"},
        {{"optimum", "--scenario", "@"}, ".ini"},
        {{"optimum", "--incumbent", "@"}, ".so"},
        {{"optimum", "--db", "@"}, ".db", "", false},
        {{"policies", "--policy", "@"}, ".so"},
        {{"merge", "out/m.db", "@"}, ".db"},
        {{"merge", "@", "valid.db"}, ".db", "", false},
        {{"export", "--db", "@", "--out", "out/e.csv"}, ".db"},
        {{"report", "--db", "@"}, ".db"},
    };
}

std::vector<Case> generated_input_cases() {
    std::vector<Case> out;
    for (const Slot& slot : input_slots()) {
        std::vector<std::pair<std::string, std::string>> kinds = {{"fifo", kFifo},
                                                                  {"folder", kFolder}};
        if (slot.may_be_missing) kinds.emplace_back("missing", "");
        if (slot.ext == ".so") kinds.emplace_back("cut", kPluginCut);
        if (slot.ext == ".dqn") kinds.emplace_back("cut", kModelCut);
        for (const auto& [kind, content] : kinds) {
            const std::string name = kind + slot.ext;
            Case c{slot.args, name};
            for (auto& a : c.args) a = replace_all(a, "@", name);
            if (kind != "missing") c.files.emplace_back(name, content);
            if (!slot.lines.empty())
                c.files.emplace_back("in.ini", kCampaign + replace_all(slot.lines, "@", name));
            else if (c.args[0] == "campaign" && c.args[1] != name)
                c.files.emplace_back("in.ini", kCampaign);
            out.push_back(std::move(c));
        }
    }
    return out;
}

// The database names SQLite reads as no file (every command that takes one), an output over
// an input (by name, another name, a symlink, the -wal SQLite would read), and --where texts
// that would change the query's shape or run more than a pure expression.
std::vector<Case> db_cases() {
    std::vector<Case> out;
    const std::vector<std::string> names = {":memory:", "file:out/x.db?mode=memory",
                                            "file:out/x.db", "file::memory:?cache=shared"};
    for (const auto& name : names) {
        for (const char* command : {"run", "train", "optimum", "export", "report"}) {
            std::vector<std::string> args = {command, "--db", name};
            if (std::string(command) == "export") args.insert(args.end(), {"--out", "out/e.csv"});
            out.push_back({args, "--db"});
        }
        out.push_back({{"campaign", "c.ini", "--db", name}, "--db", {{"c.ini", kCampaign}}});
        out.push_back({{"merge", name, "valid.db"}, "OUT.db"});
        out.push_back({{"merge", "out/m.db", name}, "IN.db"});
    }
    const std::vector<std::pair<std::string, std::string>> link = {{"link.db", "@valid.db"}};
    for (const char* over : {"valid.db", "./valid.db", "link.db", "valid.db-wal", "valid.db-shm",
                             "valid.db-journal"}) {
        out.push_back({{"export", "--db", "valid.db", "--out", over}, "--db valid.db", link});
        out.push_back({{"merge", over, "valid.db"}, "IN.db valid.db", link});
    }
    out.push_back({{"export", "--db", "link.db", "--out", "valid.db-wal"}, "--db link.db", link});
    out.push_back({{"export", "--db", "e.csv.partial", "--out", "e.csv"},
                   "--db e.csv.partial",
                   {{"e.csv.partial", kResultsDb}}});
    out.push_back({{"export", "--db", "valid.db", "--out", "out"}, "--out"});
    out.push_back({{"report", "--db", "valid.db", "--out", "valid.db"}, "--db valid.db"});
    for (const char* name : {"fig9a.dat", "report.md"})
        out.push_back(
            {{"report", "--db", name, "--out", "."}, "--db "s + name, {{name, kResultsDb}}});
    out.push_back({{"train", "--out", "out/x.db", "--db", "out/x.db"}, "--db out/x.db"});
    out.push_back({{"train", "--out", "valid.db", "--db", "link.db"}, "--db link.db", link});
    out.push_back({{"train", "--scenario", "s.ini", "--out", "s.ini"},
                   "--scenario s.ini",
                   {{"s.ini", "name = s\n"}}});
    out.push_back({{"run", "--again", "--no-store"}, "--again"});
    // The dqn trainer's scratch beside the model, an output that is a FIFO (a device likewise:
    // the rename replaced the node), and the Slurm scripts over the database they merge into.
    out.push_back({{"train", "--out", "q.bin", "--db", "q.bin.partial.improve"},
                   "--db q.bin.partial.improve",
                   {{"q.bin.partial.improve", kResultsDb}}});
    out.push_back({{"export", "--db", "valid.db", "--out", "f.csv"}, "a FIFO", {{"f.csv", kFifo}}});
    out.push_back({{"train", "--out", "f.dqn"}, "a FIFO", {{"f.dqn", kFifo}}});
    out.push_back({{"report", "--db", "valid.db", "--out", "."}, "a FIFO", {{"report.md", kFifo}}});
    out.push_back(
        {{"campaign", "in.ini", "--slurm-array", "2", "--slurm-out", ".", "--db", "array.sbatch"},
         "--db array.sbatch",
         {{"in.ini", kCampaign}, {"array.sbatch", kResultsDb}}});
    out.push_back({{"run", "--campaign-name", ""}, "--campaign-name"});
    for (const char* where :
         {"run_id = 1 )--", "1) OR (1", "run_id = 1 /* x */", "load_extension('x')",
          "readfile('/etc/passwd') IS NOT NULL", "sqlite_compileoption_used('x')", "(run_id = 1"})
        out.push_back(
            {{"export", "--db", "valid.db", "--out", "out/e.csv", "--where", where}, "where"});
    return out;
}

// Files every case's folder holds; the ones a case names come on top.
const std::vector<std::pair<std::string, std::string>> kCommonFiles = {
    {"notes.txt", "not a database\n"},
    {"foreign.db", kForeignDb},
    {"valid.db", kResultsDb},
    {"bin.ini", "\x01\x02\x03\xff\xfe\xfd\n"},
};

std::vector<Case> all_cases() {
    std::vector<Case> all;
    std::size_t n = 0;
    add_key_cases(scenario_table(), all, n);
    add_key_cases(comm::comm_keys(), all, n);
    for (auto* more : {&run_cases, &file_cases, &campaign_cases, &other_cases, &nonsense_cases,
                       &generated_input_cases, &db_cases, &slurm_cases})
        for (Case& c : more()) all.push_back(std::move(c));
    add_policy_number_cases(all);
    return all;
}

// The two databases, made once and copied into every folder that has them.
const fs::path& database(const std::string& which) {
    static const fs::path dir = scratch("seqalloc-bad-input-fixtures");
    static const fs::path foreign = [] {
        SQLite::Database db((dir / "foreign.db").string(),
                            SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
        db.exec("CREATE TABLE notes (x TEXT)");
        return dir / "foreign.db";
    }();
    static const fs::path results = [] {
        ResultStore store((dir / "valid.db").string());
        return dir / "valid.db";
    }();
    // Campaign C (named `in`) stored by this build, its `streams` rows then removed: what a
    // build before the one-way policy streams (db2f6ee) left.
    static const fs::path layout1 = [] {
        std::ofstream(dir / "in.ini") << kCampaign;
        fs::create_directory_symlink(fs::path(SEQALLOC_SOURCE_DIR) / "scenarios",
                                     dir / "scenarios");
        const auto r =
            test::run_all(test::seqalloc_exe(),
                          {{{"campaign", "in.ini", "--db", "old.db", "-q"}, dir, 20}}, dir, 1);
        REQUIRE(r.at(0).code == 0);
        SQLite::Database db((dir / "old.db").string(), SQLite::OPEN_READWRITE);
        REQUIRE(db.exec("DELETE FROM param_set_row WHERE name = 'streams'") > 0);
        return dir / "old.db";
    }();
    if (which == kLayout1Db) return layout1;
    return which == kForeignDb ? foreign : results;
}

std::string file_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

// A DQN model file of a small net for k = 3.
std::string model_bytes() {
    dqn::Model m;
    m.header = {{"state", dqn::kStateDef},
                {"actions", dqn::kActionDef},
                {"k", "3"},
                {"load_scale", "25"},
                {"leak", "0.01"}};
    m.net = dqn::Mlp({13, 16, 8}, 0.01f);
    return dqn::serialize(m);
}

// A model file that is all it should be (magic, header, count, checksum) but for its length:
// the header's layers need 538 million weights, the file holds 14,000.
std::string huge_model_bytes() {
    const std::string header =
        std::string("actions=") + dqn::kActionDef +
        "\nk=4\nlayers=16,65536,8192,10\nleak=0.01\nload_scale=25\nstate=" + dqn::kStateDef + "\n";
    const auto put = [](std::string& s, auto v) {
        s.append(reinterpret_cast<const char*>(&v), sizeof v);
    };
    std::string s = "SQDQNMDL";
    put(s, dqn::kModelFormat);
    put(s, static_cast<std::uint32_t>(header.size()));
    s += header;
    put(s, std::uint64_t{17} * 65536 + std::uint64_t{65537} * 8192 + std::uint64_t{8193} * 10);
    s.append(14000 * sizeof(float), '\0');
    put(s, dqn::fnv1a64(s.data(), s.size()));
    return s;
}

void make_special(const fs::path& p, const std::string& content) {
    if (content == kFifo) {
        REQUIRE(::mkfifo(p.c_str(), 0644) == 0);
    } else if (content == kPluginCut || content == kPluginOtherMachine) {
        std::string so = file_bytes(SEQALLOC_GREEDY_PLUGIN);
        if (content == kPluginCut) so.resize(3000);
        if (content == kPluginOtherMachine) so[18] = 22, so[19] = 0;  // e_machine: EM_S390
        std::ofstream(p, std::ios::binary) << so;
    } else if (content == kModelCut) {
        const std::string m = model_bytes();
        std::ofstream(p, std::ios::binary) << m.substr(0, m.size() / 2);
    } else if (content == kModelHuge) {
        std::ofstream(p, std::ios::binary) << huge_model_bytes();
    } else if (content == kModelHole) {
        std::ofstream(p, std::ios::binary) << "SQDQNMDL";
        fs::resize_file(p, (std::uintmax_t{1} << 30) + 8);  // sparse: no disk space
    }
}

void make_file(const fs::path& p, const std::string& content) {
    if (!content.empty() && content[0] == '@')
        fs::create_symlink(content.substr(1), p);  // "@target": a symlink to target
    else if (content == kFolder)
        fs::create_directories(p);
    else if (content == kForeignDb || content == kResultsDb || content == kLayout1Db)
        fs::copy_file(database(content), p);
    else if (is_marker(content))
        make_special(p, content);
    else
        std::ofstream(p, std::ios::binary) << content;
}

// The case's folder: its files, the shipped scenarios (as scenarios/) and an empty out/.
std::set<std::string> prepare(const fs::path& dir, const Case& c) {
    fs::create_directories(dir / "out");
    fs::create_directory_symlink(fs::path(SEQALLOC_SOURCE_DIR) / "scenarios", dir / "scenarios");
    std::set<std::string> names{"out", "scenarios"};
    for (const auto* files : {&kCommonFiles, &c.files})
        for (const auto& [name, content] : *files) {
            fs::remove_all(dir / name);
            make_file(dir / name, content);
            names.insert(name);
        }
    return names;
}

// The folder's entries, but for the -wal and -shm files SQLite leaves beside a database it
// only read (a results database is in WAL mode): reading is not writing.
std::set<std::string> entries(const fs::path& dir) {
    std::set<std::string> out;
    for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
    for (auto it = out.begin(); it != out.end();) {
        const std::string& n = *it;
        const bool sidecar = n.size() > 4 && (n.ends_with("-wal") || n.ends_with("-shm")) &&
                             out.count(n.substr(0, n.size() - 4));
        it = sidecar ? out.erase(it) : std::next(it);
    }
    return out;
}

// --- the table of docs/bad_input.md

std::string shell_word(const std::string& a) {
    const std::string shown = keys::escaped(a, 60);
    if (!a.empty() && a.find_first_of(" \t'\"\\$*?;&|<>()#") == std::string::npos && shown == a)
        return a;
    std::string quoted = shown == a ? "'" : "$'";
    return quoted.append(replace_all(shown, "'", "\\'")).append("'");
}

// A Markdown table cell as code: '|' escaped, longer fences around a backtick.
std::string code_cell(const std::string& text) {
    const std::string t = replace_all(text, "|", "\\|");
    return t.find('`') == std::string::npos ? "`" + t + "`" : "`` " + t + " ``";
}

std::string shown_file(const std::string& content) {
    if (is_marker(content)) return content;
    const bool campaign = content.rfind(kCampaign, 0) == 0;
    const std::string body = campaign ? content.substr(kCampaign.size()) : content;
    if (campaign && body.empty()) return "C";
    return (campaign ? "C + " : "") + code_cell(keys::escaped(replace_all(body, "\n", "\\n"), 80));
}

std::string table(const std::vector<Case>& cases, const std::vector<std::string>& messages) {
    std::string t = "Arguments a case does not give:\n\n| command | added |\n|---|---|\n";
    for (const auto& [command, defaults] : kDefaults) {
        std::string added;
        for (const auto& a : defaults) added.append(added.empty() ? "" : " ").append(a);
        t += fmt::format("| `{}` | `{}` |\n", command, added);
    }
    t += "\n| # | input | field named | message |\n|---|---|---|---|\n";
    for (std::size_t i = 0; i < cases.size(); ++i) {
        std::string input;
        for (const auto& a : cases[i].args) {
            if (!input.empty()) input += ' ';
            input += shell_word(a);
        }
        input = code_cell(input);
        for (const auto& [name, content] : cases[i].files)
            input += "<br>" + name + ": " + shown_file(content);
        t += fmt::format("| {} | {} | {} | {} |\n", i + 1, input,
                         code_cell(keys::escaped(cases[i].field)), code_cell(messages[i]));
    }
    return t;
}

// The message as the docs show it: without the case's folder, the source or the build folder.
std::string portable(std::string m, const fs::path& dir) {
    m = replace_all(m, dir.string(), ".");
    m = replace_all(m, fs::path(SEQALLOC_SOURCE_DIR).string(), "$SRC");
    const char* build = std::getenv("SEQALLOC_BUILD_DIR");
    m = replace_all(m, build ? build : SEQALLOC_TEST_BUILD_DIR, "$BUILD");
    if (!m.empty() && m.back() == '\n') m.pop_back();
    return m;
}

// Whether the stderr text is one line of printable text (the escaping worked).
bool one_printable_line(const std::string& err) {
    if (err.empty() || err.back() != '\n') return false;
    for (std::size_t i = 0; i + 1 < err.size(); ++i)
        if (static_cast<unsigned char>(err[i]) < 0x20 || err[i] == 0x7f) return false;
    return true;
}

// docs/bad_input.md holds the generated table between two markers; SEQALLOC_UPDATE_DOCS=1
// rewrites it there, otherwise it must match.
void check_docs(const std::string& generated) {
    const fs::path doc = fs::path(SEQALLOC_SOURCE_DIR) / "docs" / "bad_input.md";
    const std::string begin = "<!-- cases: generated by tests/test_bad_input.cpp -->\n",
                      end = "<!-- end of cases -->\n";
    std::ifstream in(doc, std::ios::binary);
    std::string text(std::istreambuf_iterator<char>(in), {});
    const auto b = text.find(begin), e = text.find(end);
    REQUIRE(b != std::string::npos);
    REQUIRE(e != std::string::npos);
    const std::string committed = text.substr(b + begin.size(), e - b - begin.size());
    if (committed != generated && std::getenv("SEQALLOC_UPDATE_DOCS")) {
        text.replace(b + begin.size(), e - b - begin.size(), generated);
        std::ofstream(doc, std::ios::binary) << text;
        return;
    }
    const fs::path fresh = fs::path(SEQALLOC_TEST_BUILD_DIR) / "bad_input.generated.md";
    if (committed != generated) std::ofstream(fresh, std::ios::binary) << generated;
    INFO("docs/bad_input.md differs from the cases; the table is in "
         << fresh.string() << " (or run the test with SEQALLOC_UPDATE_DOCS=1)");
    CHECK(committed == generated);
}

}  // namespace

TEST_CASE("bad input: every case exits 2 with one line naming the field and writes nothing") {
    const std::vector<Case> cases = all_cases();
    CHECK(cases.size() >= 200);
    const fs::path root = scratch("seqalloc-bad-input");
    fs::create_directories(root / "capture");
    std::vector<test::Invocation> calls;
    std::vector<std::set<std::string>> before;
    for (std::size_t i = 0; i < cases.size(); ++i) {
        const fs::path dir = root / std::to_string(i + 1);
        before.push_back(prepare(dir, cases[i]));
        calls.push_back({with_defaults(cases[i].args), dir, 20});
    }
    const auto results = test::run_all(test::seqalloc_exe(), calls, root / "capture", 4);
    std::vector<std::string> messages;
    double slowest = 0;
    for (std::size_t i = 0; i < cases.size(); ++i) {
        const fs::path dir = root / std::to_string(i + 1);
        const test::Exit& r = results[i];
        std::string args;
        for (const auto& a : calls[i].args) args.append(" ").append(shell_word(a));
        INFO("case " << i + 1 << ": seqalloc" << args << "\nstderr: " << r.err
                     << "\nstdout: " << r.out);
        CHECK(r.code == 2);
        CHECK(one_printable_line(r.err));
        CHECK(r.err.find(cases[i].field) != std::string::npos);
        CHECK(r.out.empty());
        CHECK(fs::is_empty(dir / "out"));
        CHECK(entries(dir) == before[i]);
        messages.push_back(portable(r.err, dir));
        slowest = std::max(slowest, r.seconds);
    }
    WARN(cases.size() << " cases; the slowest took " << slowest << " s");
    check_docs(table(cases, messages));
}

// --- regressions: each of these was accepted, hung, crashed or wrote before

namespace {
struct Single {
    test::Exit exit;
    fs::path dir;
};
Single single(const Case& c, unsigned timeout_s = 20, std::uint64_t address_space = 0,
              std::vector<std::string> env = {}) {
    static int n = 0;
    static const fs::path root = scratch("seqalloc-bad-input-single");
    const fs::path dir = root / std::to_string(++n);
    prepare(dir, c);
    fs::create_directories(root / "capture");
    for (auto& kv : env) kv = replace_all(kv, "@", dir.string());
    const auto r =
        test::run_all(test::seqalloc_exe(),
                      {{with_defaults(c.args), dir, timeout_s, std::move(env), address_space}},
                      root / "capture", 1);
    return {r.at(0), dir};
}
}  // namespace

TEST_CASE("bad input: a folder is not a scenario file (it ran the defaults under its name)") {
    for (const char* name : {"dir", "dir/"}) {
        const Single s = single({{"bounds", "--scenario", name}, "", {{"dir", kFolder}}});
        INFO(s.exit.err);
        CHECK(s.exit.code == 2);
        CHECK(s.exit.err.find("--scenario " + std::string(name) + ": not a file") !=
              std::string::npos);
        CHECK(s.exit.out.empty());
    }
    const Single c = single({{"campaign", "in.ini"},
                             "",
                             {{"in.ini", kCampaign + "[x]\nscenario = dir\n"}, {"dir", kFolder}}});
    INFO(c.exit.err);
    CHECK(c.exit.code == 2);
    CHECK(c.exit.err.find("in.ini, line 6: scenario = dir: not a file") != std::string::npos);
    CHECK(fs::is_empty(c.dir / "out"));
}

TEST_CASE("bad input: a NUL byte in a value is refused (it cut the value short)") {
    const Single name = single(scenario_file(nul("name = ab", "cd\n"), ""));
    INFO(name.exit.err);
    CHECK(name.exit.code == 2);
    CHECK(name.exit.err.find("line 1: name = ab\\x00cd: must not hold a NUL byte") !=
          std::string::npos);
    // The scenario path went to the file system as "scenarios/case1.ini".
    const Single path = single({{"campaign", "in.ini", "--dry-run"},
                                "",
                                {{"in.ini", "[campaign]\npolicy = greedy\n" +
                                                nul("scenario = scenarios/case1.ini", "x\n")}}});
    INFO(path.exit.err);
    CHECK(path.exit.code == 2);
    CHECK(path.exit.err.find("line 3: scenario = scenarios/case1.ini\\x00x") != std::string::npos);
    CHECK(path.exit.out.empty());
}

TEST_CASE("bad input: integers and reals take one syntax, and the message gives the range") {
    struct Expect {
        std::vector<std::string> args;
        std::string message;
    } cases[] = {
        // strtoll took leading blanks
        {{"run", "--runs", " 5"}, "runs =  5: must be an integer in [1, 100000000]"},
        // one declaration and parser of --runs / --first-run (parse_run_range), each command's range
        {{"optimum", "--runs", "1000001"}, "runs = 1000001: must be an integer in [1, 1000000]"},
        {{"optimum", "--first-run", "-1"},
         "first-run = -1: must be an integer in [0, 4611686018427387904]"},
        {{"run", "--threads", "\t2"}, "threads = \\x092: must be an integer in [1, 256]"},
        // reals refused hex, inf and nan, but without naming the range
        {{"bounds", "--alpha", "inf"}, "alpha = inf: must be a number in [0, 100]"},
        {{"bounds", "--p_leak", "0x1p-3"}, "p_leak = 0x1p-3: must be a number in [0, 1]"},
        {{"bounds", "--mu_low", "nan"}, "mu_low = nan: must be a number in [0, 1000000000]"},
        {{"bounds", "--robots", "0x10"}, "robots = 0x10: must be an integer in [2, 4096]"},
        {{"bounds", "--hop_delay", "1e999"}, "hop_delay = 1e999: must be a number in [0, 1000000]"},
    };
    for (const auto& e : cases) {
        const Single s = single({e.args, ""});
        INFO(s.exit.err);
        CHECK(s.exit.code == 2);
        CHECK(s.exit.err.find(e.message) != std::string::npos);
    }
    // The same forms are valid for both: a sign, and for a real a fraction and an exponent.
    for (const char* alpha : {"+0.5", ".5", "5.", "2e-1", "0"}) {
        const Single s = single({{"bounds", "--alpha", alpha, "--robots", "+5"}, ""});
        INFO(alpha << ": " << s.exit.err);
        CHECK(s.exit.code == 0);
    }
    // A policy's options take the same forms (an integer a sign, a real a fraction and an
    // exponent), and refuse "2.0" for an integer with the words of a scenario key.
    const std::string opt = "--policy-opt";
    const Single run = single({{"run", "--policy", "rollout", opt, "samples=+1", opt,
                                "candidates=+2", opt, "horizon=+1", opt, "gamma=+.5"},
                               ""});
    INFO(run.exit.err);
    CHECK(run.exit.code == 0);
    const Single dry = single({{"campaign", "in.ini", "--dry-run"},
                               "",
                               {{"in.ini", kCampaign + "[r]\npolicy = rollout\nrollout.samples = "
                                                       "+2\nrollout.gamma = 5e-1\n"}}});
    INFO(dry.exit.err);
    CHECK(dry.exit.code == 0);
    const Single key = single({{"bounds", "--robots", "2.0"}, ""});
    const Single option = single({{"run", "--policy", "rollout", opt, "candidates=2.0"}, ""});
    CHECK(key.exit.err.find("robots = 2.0: must be an integer in [2, 4096]") != std::string::npos);
    CHECK(option.exit.err.find("rollout.candidates = 2.0: must be an integer in [1, 64]") !=
          std::string::npos);
}

TEST_CASE("bad input: outputs in a missing folder are refused, the folder is not created") {
    const std::vector<std::vector<std::string>> calls = {
        {"run", "--db", "out/a/b/r.db"},
        {"train", "--db", "out/a/b/t.db"},
        {"train", "--no-store", "--out", "out/a/b/m.dqn"},
        {"merge", "out/a/b/m.db", "valid.db"},
        {"campaign", "in.ini", "--db", "out/a/b/c.db"},
    };
    for (const auto& args : calls) {
        const Single s = single({args, "", {{"in.ini", kCampaign}}});
        INFO(s.exit.err);
        CHECK(s.exit.code == 2);
        CHECK(s.exit.err.find("the folder out/a/b does not exist") != std::string::npos);
        CHECK(fs::is_empty(s.dir / "out"));
    }
}

TEST_CASE("bad input: messages show binary bytes of the input escaped, never raw") {
    const std::pair<std::string, std::string> cases[] = {
        {"rob\x01ots = 5\n", "unknown scenario key 'rob\\x01ots'"},
        {"robots = 5\xff\n", "robots = 5\\xff: must be"},
        {"robots = 5\x1b[2J\n", "robots = 5\\x1b[2J: must be"},
        {"[sec\x7f\n", "'[sec\\x7f': a section header"},
        {"robots = 5\xe2\x80\xae\n", "robots = 5\\xe2\\x80\\xae: must be"},  // direction override
    };
    for (const auto& [text, shown] : cases) {
        const Single s = single(scenario_file(text, ""));
        INFO(keys::escaped(s.exit.err));
        CHECK(s.exit.code == 2);
        CHECK(one_printable_line(s.exit.err));
        CHECK(s.exit.err.find(shown) != std::string::npos);
    }
    // UTF-8 stays as it is.
    const Single s = single(scenario_file("name = café\nrobots = 1\n", ""));
    CHECK(s.exit.err.find("line 2: robots = 1") != std::string::npos);
    const Single u = single(scenario_file("robøts = 5\n", ""));
    CHECK(u.exit.err.find("'robøts'") != std::string::npos);
}

TEST_CASE("bad input: a campaign file's range errors name the file and the line") {
    const Single s = single(campaign_file("[x]\nrobots = 3\n[y]\nrobots = 1\n", ""));
    CHECK(s.exit.code == 2);
    CHECK(s.exit.err ==
          "seqalloc campaign: campaign file in.ini, line 8: robots = 1: must be an integer in "
          "[2, 4096]\n");
    const Single r = single(campaign_file("hop_delay = 0.1, 2e6\n", ""));
    CHECK(
        r.exit.err.find("campaign file in.ini, line 5: hop_delay = 2000000: must be a number in") !=
        std::string::npos);
}

TEST_CASE("bad input: what would never end or exhaust memory is refused at once") {
    const Case cases[] = {
        // a product of sweeps: 4095 x 10^4 x 20 runs
        campaign_file("robots = 2..4096\nseed = 0..9999\n[a]\n[b]\n", "10000000 runs"),
        campaign_file("seed = 0..999999, 0..999999\n", "10^6 values"),
        {{"bounds", "--scenario", "/dev/zero"}, "not a regular file (a device)"},
        {{"run", "--policy", "dqn", "--model", "/dev/zero"}, "not a regular file (a device)"},
        {{"train", "--no-store", "--policy-opt", "hidden=99999999999"}, "dqn.hidden"},
        {{"train", "--no-store", "--policy-opt",
          "hidden=4096,4096,4096,4096,4096,4096,4096,4096,"
          "4096,4096,4096,4096,4096,4096,4096,4096,4096"},
         "dqn.hidden"},
    };
    for (const Case& c : cases) {
        const Single s = single(c, 10);
        INFO(s.exit.err);
        CHECK(s.exit.code == 2);
        CHECK(s.exit.seconds < 5);
        CHECK(s.exit.err.find(c.field) != std::string::npos);
        CHECK(fs::is_empty(s.dir / "out"));
    }
}

TEST_CASE("bad input: a rollout's value network that is not finite is refused") {
    // It ran "ok", every terminal value NaN; then it exited 1 (the error of the policy's start).
    const auto nan_weight = [](dqn::Model& m) {
        m.net.theta()[3] = std::numeric_limits<float>::quiet_NaN();
    };
    const Single s = single({{"run", "--policy", "rollout", "--policy-opt", "value=v.dqn"},
                             "",
                             {{"v.dqn", model_bytes(true, nan_weight)}}});
    INFO(s.exit.err);
    CHECK(s.exit.code == 2);
    CHECK(one_printable_line(s.exit.err));
    CHECK(s.exit.err.find("model v.dqn: weight 3 of 145 is nan: not a finite model") !=
          std::string::npos);
    CHECK(fs::is_empty(s.dir / "out"));
}

TEST_CASE("bad input: a training whose loss is not finite stops, exit 1, nothing written") {
    // lr = 1e308 wrote an all-NaN model with exit 0 (and stored it).
    const Single s = single({{"train", "--policy-opt", "lr=1e308"}, ""}, 60);
    INFO(s.exit.err);
    CHECK(s.exit.code == 1);
    CHECK(one_printable_line(s.exit.err));
    CHECK(s.exit.err.find("the training diverged: the loss of update ") != std::string::npos);
    CHECK(fs::is_empty(s.dir / "out"));
}

TEST_CASE("bad input: a campaign key with an effect in some of its runs is accepted") {
    // The rule of docs/campaigns.md: refused only where it has no effect in any run it is given
    // to; a swept key may make it ineffective in some.
    const std::string accepted[] = {
        "comm = ideal, chain\nloss_model = bernoulli\nloss_rate = 0.1\n",
        "loss_rate = 0.1\n[a]\ncomm = ideal\n[b]\ncomm = chain\nloss_model = bernoulli\n",
        "mtbf = 0, 100\nrepair = 10\n",
        // a range at the top of the seed range (hi - lo overflowed, and 2^53 was the cap)
        "seed = 9223372036854775806..9223372036854775807\n",
        "[x]\nfirst_run = 4611686018427387904\n",
    };
    for (const std::string& lines : accepted) {
        const Single s =
            single({{"campaign", "in.ini", "--dry-run"}, "", {{"in.ini", kCampaign + lines}}});
        INFO(lines << s.exit.err);
        CHECK(s.exit.code == 0);
    }
    // A scenario file's key has its effect through the campaign's keys.
    const Single f = single({{"campaign", "in.ini", "--dry-run"},
                             "",
                             {{"in.ini",
                               "[campaign]\npolicy = greedy\nscenario = lossy.ini\ncomm = chain\n"
                               "loss_model = bernoulli\n"},
                              {"lossy.ini", "loss_rate = 0.1\n"}}});
    INFO(f.exit.err);
    CHECK(f.exit.code == 0);
    const Single top =
        single({{"campaign", "in.ini", "--dry-run"},
                "",
                {{"in.ini", kCampaign + "seed = 9223372036854775806..9223372036854775807\n"}}});
    CHECK(top.exit.out.find("2 runs") != std::string::npos);
}

TEST_CASE("bad input: a broken plugin in a plugin folder is listed as such, not loaded") {
    // seqalloc policies scans the folders of SEQALLOC_PLUGIN_PATH: a plugin cut short crashed
    // it (SIGBUS) and a FIFO blocked it. Each is listed as one that cannot be loaded, exit 0
    // (the list is what was asked for); run refuses them by name with exit 2.
    const std::vector<std::pair<std::string, std::string>> files = {
        {"plugins", kFolder},
        {"plugins/seqalloc_cut.so", kPluginCut},
        {"plugins/seqalloc_fifo.so", kFifo},
        {"plugins/seqalloc_arm.so", kPluginOtherMachine},
        {"plugins/seqalloc_folder.so", kFolder}};
    const std::vector<std::string> env = {"SEQALLOC_PLUGIN_PATH=@/plugins"};
    const Single list = single({{"policies"}, "", files}, 20, 0, env);
    INFO(list.exit.out << list.exit.err);
    CHECK(list.exit.code == 0);
    CHECK(list.exit.out.find("cut        (cannot load: policy plugin ") != std::string::npos);
    CHECK(list.exit.out.find("seqalloc_cut.so: truncated or corrupt") != std::string::npos);
    CHECK(list.exit.out.find("seqalloc_fifo.so: not a regular file (a FIFO)") != std::string::npos);
    CHECK(list.exit.out.find("seqalloc_arm.so: a shared library for another machine") !=
          std::string::npos);
    CHECK(list.exit.out.find("seqalloc_folder.so: not a file (a folder)") != std::string::npos);
    CHECK(list.exit.out.find("greedy") != std::string::npos);  // the others are still listed
    for (const char* name : {"cut", "fifo", "arm"}) {
        const Single run = single({{"run", "--policy", name}, "", files}, 20, 0, env);
        INFO(name << ": " << run.exit.err);
        CHECK(run.exit.code == 2);
        CHECK(run.exit.err.find("seqalloc_" + std::string(name) + ".so: ") != std::string::npos);
        CHECK(fs::is_empty(run.dir / "out"));
    }
}

TEST_CASE("bad input: a file that claims more than it holds is refused before it is allocated") {
    // Under a 1 GiB address space, an input that made seqalloc allocate what it claims ends it
    // (std::bad_alloc) or takes minutes; refused, it exits 2 at once.
    constexpr std::uint64_t kGiB = std::uint64_t{1} << 30;
    std::string seeds = "seed = 0";
    for (int i = 1; i < 1000000; ++i) seeds += ", " + std::to_string(i);
    std::string sections;
    for (int i = 0; i < 100000; ++i) sections += "[e" + std::to_string(i) + "]\n";
    const Case cases[] = {
        // 4.2 GB of weights and gradients for a 56 kB file
        {{"run", "--policy", "dqn", "--model", "m.dqn"},
         "m.dqn: corrupt or truncated",
         {{"m.dqn", kModelHuge}}},
        // read whole: 3.2 GB
        {{"run", "--policy", "dqn", "--model", "m.dqn"},
         "m.dqn: corrupt or truncated",
         {{"m.dqn", kModelHole}}},
        // 75 s and 6.9 GB, then 13 s
        {{"campaign", "in.ini", "--dry-run"},
         "more than 10000 points",
         {{"in.ini", kCampaign + seeds + "\n"}}},
        {{"campaign", "in.ini", "--dry-run"},
         "more than 10000 points",
         {{"in.ini", kCampaign + "seed = 0..999999\n"}}},
        {{"campaign", "in.ini", "--dry-run"},
         "more than 10000 points",
         {{"in.ini", kCampaign + sections}}},
    };
    for (const Case& c : cases) {
        const Single s = single(c, 20, kGiB);
        INFO(c.args[0] << " (" << c.field << "): " << s.exit.err);
        CHECK(s.exit.code == 2);
        CHECK(one_printable_line(s.exit.err));
        CHECK(s.exit.err.find(c.field) != std::string::npos);
        CHECK(fs::is_empty(s.dir / "out"));
    }
    // The largest campaign accepted (10^4 points, 10^7 runs) dry-runs within the same space.
    const Single big = single({{"campaign", "in.ini", "--dry-run"},
                               "",
                               {{"in.ini",
                                 "[campaign]\npolicy = greedy\nscenario = "
                                 "scenarios/case1.ini\nreplications = 1000\nseed = "
                                 "0..9999\n"}}},
                              120, kGiB);
    INFO(big.exit.err);
    CHECK(big.exit.code == 0);
    CHECK(big.exit.out.find("10000 points, 10000000 runs") != std::string::npos);
}
