// The key tables: every scenario and communication key is one row, and the parser, the
// range checks, the help, the stored parameters and the docs' key lists come from it.
#include <catch2/catch.hpp>
#include <fstream>
#include <set>
#include <sstream>

#include "core/config/scenario_io.hpp"

using namespace seqalloc;

namespace {
const std::vector<std::string> kExpected = {"name",
                                            "segments",
                                            "segment_length",
                                            "comm_range",
                                            "move_steps",
                                            "robots",
                                            "high_every",
                                            "mu_low",
                                            "mu_high",
                                            "mu_leak",
                                            "p_leak",
                                            "alpha",
                                            "mtbf",
                                            "failures",
                                            "repair",
                                            "failure_work",
                                            "seed",
                                            "comm",
                                            "loss_model",
                                            "loss_rate",
                                            "burst_length",
                                            "gilbert_bad_loss",
                                            "gilbert_good_loss",
                                            "hop_delay",
                                            "delay_dist",
                                            "bitrate",
                                            "step_seconds",
                                            "max_tries",
                                            "timeout",
                                            "header_bytes",
                                            "state_bytes",
                                            "action_bytes",
                                            "slot_time",
                                            "beacon_frames",
                                            "beacon_slots",
                                            "aloha_max_slots"};

// A scenario with the comm keys and the failure keys in its parameters.
ScenarioDef with_chain() {
    ScenarioDef d = default_scenario();
    d.comm.mode = comm::CommMode::chain;
    d.failure.mtbf = 1000;
    return d;
}

std::string error_of(const std::string& key, const std::string& text) {
    ScenarioDef d = with_chain();
    try {
        set_scenario_key(d, key, text);
        validate(d);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

std::string read(const std::string& rel) {
    std::ifstream in(std::string(SEQALLOC_SOURCE_DIR) + "/" + rel);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// The outside of a row's range, as text: {below, above}.
template <class C>
std::pair<std::string, std::string> outside(const keys::Key<C>& k) {
    if (k.kind == keys::Kind::integer)
        return {std::to_string(k.int_lo - 1), k.int_hi == std::numeric_limits<long long>::max()
                                                  ? std::string("9223372036854775808")
                                                  : std::to_string(k.int_hi + 1)};
    return {keys::num(k.open == keys::Open::lower ? k.lo : k.lo - 1),
            keys::num(k.open == keys::Open::upper ? k.hi : k.hi + 1)};
}

template <class C>
void check_rows(keys::Table<C> table) {
    for (const auto& k : table) {
        INFO(k.name);
        const std::string req = keys::requirement(k);
        if (k.kind == keys::Kind::integer || k.kind == keys::Kind::real) {
            const auto [below, above] = outside(k);
            CHECK(error_of(std::string(k.name), below) ==
                  std::string(k.name) + " = " + below + ": must be " + req);
            CHECK(error_of(std::string(k.name), above) ==
                  std::string(k.name) + " = " + above + ": must be " + req);
        } else {
            CHECK(error_of(std::string(k.name), "").find(std::string(k.name)) == 0);
        }
        CHECK(error_of(std::string(k.name), keys::default_text(k)).empty());
        CHECK(keys::help_line(k).find("(default " + keys::default_text(k)) != std::string::npos);
    }
}
}  // namespace

TEST_CASE("keys: one row per key, in the order of params()") {
    CHECK(scenario_keys() == kExpected);
    CHECK(std::set<std::string>(kExpected.begin(), kExpected.end()).size() == kExpected.size());
    std::vector<std::string> names;
    for (const auto& [k, v] : with_chain().params()) names.push_back(k);
    CHECK(names == kExpected);
    // Ideal scenarios without failures keep the identity they had before the communication and
    // the four failure keys existed.
    CHECK(default_scenario().params().size() == scenario_table().size() - 4);
    for (const auto& [k, v] : default_scenario().params()) CHECK(!is_failure_key(k));
}

TEST_CASE("keys: every row sets its own member and no other") {
    const auto base = with_chain().params();
    for (std::size_t i = 0; i < kExpected.size(); ++i) {
        INFO(kExpected[i]);
        ScenarioDef d = with_chain();
        // A valid value other than the default: each row's own kind decides it.
        const std::string v = kExpected[i] == "name"               ? "other"
                              : kExpected[i] == "comm"             ? "aloha"
                              : kExpected[i] == "loss_model"       ? "bernoulli"
                              : kExpected[i] == "delay_dist"       ? "uniform"
                              : kExpected[i] == "comm_range"       ? "6"
                              : kExpected[i] == "segment_length"   ? "6"
                              : kExpected[i] == "gilbert_bad_loss" ? "0.5"
                              : kExpected[i] == "bitrate"          ? "2"
                              : kExpected[i] == "failures"         ? "1:0"
                              : kExpected[i] == "failure_work"     ? "kept"
                                                                   : "3";
        if (kExpected[i] == "loss_rate" || kExpected[i] == "p_leak" ||
            kExpected[i] == "gilbert_good_loss")
            set_scenario_key(d, kExpected[i], "0.25");
        else
            set_scenario_key(d, kExpected[i], v);
        const auto now = d.params();
        REQUIRE(now.size() == base.size());
        for (std::size_t j = 0; j < base.size(); ++j) CHECK((now[j] == base[j]) == (i != j));
    }
}

TEST_CASE("keys: messages, help and ranges come from the rows") {
    check_rows(scenario_table());
    check_rows(comm::comm_keys());
    CHECK(error_of("robots", "1") == "robots = 1: must be an integer in [2, 4096]");
    CHECK(error_of("high_every", "1000001") ==
          "high_every = 1000001: must be an integer in [1, 1000000]");
    CHECK(error_of("comm", "x") == "comm = x: must be one of ideal | chain | aloha");
    CHECK(error_of("name", "") == "name: must not be empty");
    CHECK(error_of("bitrate", "0.5") ==
          "bitrate = 0.5: must be 0 (no airtime) or at least 1 bit/s");
    po::options_description desc;
    add_scenario_options(desc);
    std::ostringstream help;
    help << desc;
    for (const auto& k : kExpected) CHECK(help.str().find("--" + k + " ") != std::string::npos);
    CHECK(help.str().find("--robots 2..4096") != std::string::npos);
    CHECK(help.str().find("(default 0.05 time steps)") != std::string::npos);
}

TEST_CASE("keys: a conditional key has an effect exactly where its condition holds") {
    // The defaults (comm = ideal, no failures): only the rows without a condition act.
    const ScenarioDef none = default_scenario();
    // Every condition holds: aloha, Gilbert loss, a delay, an airtime, failures.
    ScenarioDef all = default_scenario();
    for (const auto& [k, v] :
         std::vector<std::pair<std::string, std::string>>{{"comm", "aloha"},
                                                          {"loss_model", "gilbert"},
                                                          {"loss_rate", "0.1"},
                                                          {"hop_delay", "0.1"},
                                                          {"bitrate", "1000"},
                                                          {"mtbf", "100"}})
        apply_scenario_key(all, k, v);
    validate(all);
    for (const auto& key : scenario_keys()) {
        INFO(key);
        CHECK(key_effective(all, key));
        CHECK(key_effective(none, key) == key_condition(key).empty());
    }
    // One condition off at a time turns off the rows that name it.
    ScenarioDef chain = all;
    apply_scenario_key(chain, "comm", "chain");
    CHECK_FALSE(key_effective(chain, "slot_time"));
    CHECK(key_effective(chain, "loss_rate"));
    ScenarioDef bernoulli = all;
    apply_scenario_key(bernoulli, "loss_model", "bernoulli");
    CHECK_FALSE(key_effective(bernoulli, "burst_length"));
    CHECK(key_effective(bernoulli, "max_tries"));
    ScenarioDef no_delay = all;
    apply_scenario_key(no_delay, "hop_delay", "0");
    CHECK_FALSE(key_effective(no_delay, "delay_dist"));
    ScenarioDef no_air = all;
    apply_scenario_key(no_air, "bitrate", "0");
    CHECK_FALSE(key_effective(no_air, "step_seconds"));
    ScenarioDef scripted = none;
    apply_scenario_key(scripted, "failures", "10:1");
    CHECK(key_effective(scripted, "repair"));
    // The message names the key and the condition.
    try {
        refuse_ineffective(none, {"robots", "loss_rate"});
        FAIL("refuse_ineffective accepted loss_rate with comm = ideal");
    } catch (const InputError& e) {
        CHECK(std::string(e.what()) ==
              "loss_rate: has no effect here; it applies only when comm != ideal and loss_model "
              "!= none");
    }
}

TEST_CASE("keys: the docs' key lists are the tables") {
    CHECK(read("docs/model.md").find(scenario_keys_markdown()) != std::string::npos);
    CHECK(read("docs/protocols.md").find(comm_keys_markdown()) != std::string::npos);
}

TEST_CASE("keys: integers and reals take one decimal syntax, nothing else") {
    for (const char* ok : {"0", "7", "+7", "-7", "007", "-0"}) {
        INFO(ok);
        long long i = 0;
        double d = 0;
        CHECK(keys::parse_integer_text(ok, i) == keys::Parsed::ok);
        CHECK(keys::parse_real_text(ok, d) == keys::Parsed::ok);
        CHECK(static_cast<double>(i) == d);
    }
    for (const char* ok : {"1.5", ".5", "5.", "1e3", "1E-3", "+2.5e+2", "-0.0"}) {
        INFO(ok);
        long long i = 0;
        double d = 0;
        CHECK(keys::parse_integer_text(ok, i) == keys::Parsed::syntax);
        CHECK(keys::parse_real_text(ok, d) == keys::Parsed::ok);
    }
    for (const char* bad :
         {"",      " ",   " 5",       "5 ",  "0x10", "0X10", "inf", "-inf",  "nan", "NaN",
          "1e",    "e5",  ".",        "+",   "-",    "+-5",  "5x",  "1_000", "1,5", "1.5.",
          "0x1p3", "--1", "infinity", "\t1", "1e+",  ".e1",  "1 0", "٣",     "５"}) {
        INFO(bad);
        long long i = 0;
        double d = 0;
        CHECK(keys::parse_integer_text(bad, i) == keys::Parsed::syntax);
        CHECK(keys::parse_real_text(bad, d) == keys::Parsed::syntax);
        CHECK_THROWS_AS(parse_integer("f", bad, 0, 10), InputError);
    }
    long long big = 0;
    CHECK(keys::parse_integer_text(std::string("5\0", 2), big) == keys::Parsed::syntax);
    double huge = 0;
    CHECK(keys::parse_integer_text("9223372036854775808", big) == keys::Parsed::out_of_range);
    CHECK(keys::parse_integer_text("-9223372036854775808", big) == keys::Parsed::ok);
    CHECK(keys::parse_real_text("1e999", huge) == keys::Parsed::out_of_range);
    CHECK(parse_integer("runs", "+5", 1, 10) == 5);
    // Every number key refuses the other forms with its whole requirement.
    for (const auto& k : scenario_table()) {
        if (k.kind != keys::Kind::integer && k.kind != keys::Kind::real) continue;
        for (const char* bad : {"0x10", "inf", "nan", "", " 1", "1 "}) {
            INFO(k.name << " = '" << bad << "'");
            CHECK(error_of(std::string(k.name), bad) ==
                  std::string(k.name) + " = " + bad + ": must be " + keys::requirement(k));
        }
    }
}

TEST_CASE("keys: escaped shows control bytes, bytes that are not UTF-8 and line breaks as \\xHH") {
    CHECK(keys::escaped("plain text, 1.5 [x] \\ \"q\"") == "plain text, 1.5 [x] \\ \"q\"");
    CHECK(keys::escaped(std::string("a\0b", 3)) == "a\\x00b");
    CHECK(keys::escaped("\x01\x1f\x7f\n\t\r") == "\\x01\\x1f\\x7f\\x0a\\x09\\x0d");
    CHECK(keys::escaped("\xff\xfe") == "\\xff\\xfe");
    CHECK(keys::escaped("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x99\x82") ==
          "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x99\x82");         // UTF-8 as it is
    CHECK(keys::escaped("\xc3") == "\\xc3");                    // a truncated sequence
    CHECK(keys::escaped("\xc0\xaf") == "\\xc0\\xaf");           // overlong '/'
    CHECK(keys::escaped("\xed\xa0\x80") == "\\xed\\xa0\\x80");  // a surrogate
    CHECK(keys::escaped("\xc2\x85") == "\\xc2\\x85");           // C1 next line
    CHECK(keys::escaped("\xe2\x80\xa8") == "\\xe2\\x80\\xa8");  // line separator
    CHECK(keys::escaped("\xe2\x80\xae") == "\\xe2\\x80\\xae");  // right-to-left override
    CHECK(keys::escaped(std::string(200, 'x')) == std::string(160, 'x') + "...");
    for (const std::string s : {"a\x01\xff\xe2\x80\xae", "caf\xc3\xa9\n", "\\x01"})
        CHECK(keys::escaped(keys::escaped(s)) == keys::escaped(s));
    CHECK(error_of("robots", "5\x01") == "robots = 5\\x01: must be an integer in [2, 4096]");
    CHECK(error_of("name", "a\x01") == "name = a\\x01: must be a text without control characters");
}
