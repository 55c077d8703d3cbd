// A policy's declared integer and real options take the numbers a scenario key takes, with the
// same words in the message (core/runtime/plugin_loader.cpp reads them with the key tables'
// parsers): every numeric row of the scenario and communication tables, declared as an Option
// with the same range, must accept and refuse the same texts as the row, and the policy must
// read an accepted text as the value the host checked.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/config/scenario.hpp"
#include "core/runtime/plugin_loader.hpp"
#include "core/world/comm/comm_config.hpp"

using namespace seqalloc;

namespace {

// Texts in and out of the one number syntax; each row adds its bounds and their neighbours.
const std::vector<std::string> kForms = {"3",
                                         "+3",
                                         "-3",
                                         "0",
                                         "-0",
                                         "+0",
                                         "2.0",
                                         "3.",
                                         "1e2",
                                         "1E2",
                                         ".5",
                                         "5.",
                                         "+0.5",
                                         "-.5",
                                         "2e-1",
                                         "1e+2",
                                         "1e999",
                                         "inf",
                                         "-inf",
                                         "nan",
                                         "0x10",
                                         "0x1p3",
                                         " 3",
                                         "3 ",
                                         "",
                                         "+",
                                         "-",
                                         "+-1",
                                         "--1",
                                         "1,5",
                                         "1_0",
                                         "\xd9\xa3",
                                         "e3",
                                         ".",
                                         "1e",
                                         "1e+",
                                         "4.9e-324",
                                         "1e-400",
                                         "9223372036854775807",
                                         "9223372036854775808",
                                         "-9223372036854775809"};

// The Option a plugin would declare for row `k`; false when the row's range does not fit one
// (an Option's bounds are doubles: integer bounds beyond 2^53 are not exact there).
template <class C>
bool as_option(const keys::Key<C>& k, Option& o) {
    o.name = "x";
    if (k.kind == keys::Kind::integer) {
        if (std::abs(static_cast<double>(k.int_lo)) > 1e15 ||
            std::abs(static_cast<double>(k.int_hi)) > 1e15)
            return false;
        o.type = OptionType::integer;
        o.lo = static_cast<double>(k.int_lo);
        o.hi = static_cast<double>(k.int_hi);
        return true;
    }
    if (k.kind != keys::Kind::real) return false;
    o.type = OptionType::real;
    o.lo = k.lo;
    o.hi = k.hi;
    o.flags = kOptionRun | (k.open == keys::Open::lower   ? kOptionLowOpen
                            : k.open == keys::Open::upper ? kOptionHighOpen
                                                          : 0);
    return true;
}

// "" when the row takes `text` (parsed and in range), else its message from "must be" on.
template <class C>
std::string key_problem(const keys::Key<C>& k, const std::string& text) {
    C c{};
    try {
        k.set(c, k, text);
        keys::check(k, c);
        return {};
    } catch (const InputError& e) {
        const std::string m = e.what();
        const auto at = m.find("must be");
        return at == std::string::npos ? m : m.substr(at);
    }
}

template <class C>
int compare_table(keys::Table<C> table) {
    int rows = 0;
    for (const keys::Key<C>& k : table) {
        Option o;
        if (!as_option(k, o)) continue;
        ++rows;
        std::vector<std::string> texts = kForms;
        for (double b : {o.lo, o.hi})
            for (double d : {-1.0, 0.0, 1.0}) {
                const std::string t = k.kind == keys::Kind::integer
                                          ? std::to_string(static_cast<long long>(b + d))
                                          : keys::num(b + d);
                texts.push_back(t);
                texts.push_back("+" + t);
            }
        for (const std::string& t : texts) {
            INFO(k.name << " = '" << t << "'");
            const std::string by_key = key_problem(k, t), by_option = option_value_problem(o, t);
            CHECK(by_option == by_key);
            if (!by_option.empty()) continue;
            // The policy reads it (PolicyConfig, strtod) as the value the host checked.
            const PolicyConfig cfg{{{"x", t}}};
            C c{};
            k.set(c, k, t);
            if (k.kind == keys::Kind::real) {
                CHECK(keys::num(cfg.real("x")) == k.get(c));
            } else if (const long long v = std::stoll(k.get(c)); std::in_range<int>(v)) {
                CHECK(cfg.integer("x") == v);
            }
        }
    }
    return rows;
}

}  // namespace

TEST_CASE("policy options and scenario keys accept the same numbers, with the same message") {
    CHECK(compare_table(scenario_table()) >= 10);
    CHECK(compare_table(comm::comm_keys()) >= 5);
}

TEST_CASE("an integer option takes a sign, not a fraction; the message is a scenario key's") {
    const Option samples{.name = "samples", .type = OptionType::integer, .lo = 1, .hi = 1000};
    CHECK(option_value_problem(samples, "+3").empty());
    CHECK(option_value_problem(samples, "1000").empty());
    for (const char* bad : {"2.0", "3.", "1e2", "0x10", "1001", "0", " 3"})
        CHECK(option_value_problem(samples, bad) == "must be an integer in [1, 1000]");
    const Option horizon{.name = "horizon", .type = OptionType::real, .lo = 0, .hi = 1e12};
    CHECK(option_value_problem(horizon, "+2.5").empty());
    CHECK(option_value_problem(horizon, "inf") == "must be a number in [0, 1000000000000]");
    const Option gamma{.name = "gamma",
                       .type = OptionType::real,
                       .lo = 0,
                       .hi = 1,
                       .flags = kOptionRun | kOptionLowOpen};
    CHECK(option_value_problem(gamma, "0") == "must be a number in (0, 1]");
    CHECK(option_value_problem(gamma, "+1").empty());
}
