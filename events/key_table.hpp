// events/key_table.hpp — configuration keys as one table per config struct.
//
// A row names a key, the member it sets (a path of member pointers), its range, unit and
// help; the default is the member's value in a default-constructed struct. From the rows
// come the parsers of the CLI, of scenario and campaign files, the range checks and their
// messages, the stored parameters (run_param) and the help and docs key lists, so a key is
// written once. Header-only and free of kernel types so that the communication library
// (events/comm) and the kernel's scenario (core/) share it without a dependency cycle.
//
//   constexpr keys::Key<Cfg> kRows[] = {
//       keys::integer<&Cfg::robots>("robots", 2, 4096, "", "n_r, number of robots"),
//       keys::real<&Cfg::p_leak>("p_leak", 0.0, 1.0, "", "probability that a segment leaks"),
//   };
//   keys::set(*keys::find<Cfg>(kRows, "robots"), cfg, "7");  // parses; throws InputError
//   keys::check_all<Cfg>(kRows, cfg);  // "robots = 1: must be an integer in [2, 4096]"
#pragma once
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

namespace seqalloc {

// Bad user input: one line naming the field and its allowed range; the CLI exits with 2.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

namespace keys {

// The one text form of a double in parameters, hashes and messages: the shortest text that
// reads back as the same value (fmt's "{}"). Scenario hashes and run keys depend on it.
inline std::string num(double v) {
    return fmt::format("{}", v);
}

enum class Kind : std::uint8_t { integer, real, choice, text };
enum class Open : std::uint8_t { none, lower, upper };  // which end of a real range is open

template <class Config>
struct Key {
    std::string_view name;
    Kind kind = Kind::real;
    std::string_view unit;             // "" for counts and probabilities
    std::string_view help;             // one line, without range or default (both are generated)
    long long int_lo = 0, int_hi = 0;  // Kind::integer
    double lo = 0, hi = 0;             // Kind::real
    Open open = Open::none;
    void (*set)(Config&, const Key&, std::string_view text) = nullptr;  // parses; throws InputError
    std::string (*get)(const Config&) = nullptr;                        // the value as stored text
    bool (*in_range)(const Config&, const Key&) = nullptr;
    std::string (*choices)() = nullptr;  // Kind::choice: "a | b | c"
};

namespace detail {
template <class M>
struct member;
template <class C, class T>
struct member<T C::*> {
    using owner = C;
};
template <auto... Path>
struct root;
template <auto First, auto... Rest>
struct root<First, Rest...> {
    using type = typename member<decltype(First)>::owner;
};
template <auto... Path>
using root_of = typename root<Path...>::type;

template <auto First, auto... Rest, class Obj>
constexpr auto& at(Obj& obj) {
    if constexpr (sizeof...(Rest) == 0)
        return obj.*First;
    else
        return at<Rest...>(obj.*First);
}

[[noreturn]] inline void fail(std::string_view key, std::string_view text, std::string_view what) {
    throw InputError(fmt::format("{} = {}: must be {}", key, text, what));
}
// from_chars takes no leading '+'; the strtod/strtoll forms the files always took do.
inline std::string_view unsigned_text(std::string_view t) {
    return t.size() > 1 && t[0] == '+' && t[1] != '-' ? t.substr(1) : t;
}
template <class C>
std::string range_text(const Key<C>& k) {
    if (k.kind == Kind::integer) return fmt::format("[{}, {}]", k.int_lo, k.int_hi);
    return fmt::format("{}{}, {}{}", k.open == Open::lower ? "(" : "[", num(k.lo), num(k.hi),
                       k.open == Open::upper ? ")" : "]");
}
}  // namespace detail

// An integer key; values outside [lo, hi] are refused when parsed (they may not fit the member).
template <auto... Path>
constexpr Key<detail::root_of<Path...>> integer(std::string_view name, long long lo, long long hi,
                                                std::string_view unit, std::string_view help) {
    using C = detail::root_of<Path...>;
    Key<C> k{name, Kind::integer, unit, help, lo, hi};
    k.set = [](C& c, const Key<C>& key, std::string_view t) {
        const std::string_view d = detail::unsigned_text(t);
        long long v = 0;
        const auto [p, ec] = std::from_chars(d.data(), d.data() + d.size(), v);
        if (ec == std::errc::invalid_argument || d.empty() || p != d.data() + d.size())
            detail::fail(key.name, t, "an integer");
        if (ec == std::errc::result_out_of_range || v < key.int_lo || v > key.int_hi)
            detail::fail(key.name, t, "an integer in " + detail::range_text(key));
        auto& m = detail::at<Path...>(c);
        m = static_cast<std::remove_reference_t<decltype(m)>>(v);
    };
    k.get = [](const C& c) { return std::to_string(detail::at<Path...>(c)); };
    k.in_range = [](const C& c, const Key<C>& key) {
        const auto v = detail::at<Path...>(c);
        return std::cmp_greater_equal(v, key.int_lo) && std::cmp_less_equal(v, key.int_hi);
    };
    return k;
}

// A finite real in [lo, hi] (one end open with `open`); the range is checked by check().
template <auto... Path>
constexpr Key<detail::root_of<Path...>> real(std::string_view name, double lo, double hi,
                                             std::string_view unit, std::string_view help,
                                             Open open = Open::none) {
    using C = detail::root_of<Path...>;
    Key<C> k{name, Kind::real, unit, help, 0, 0, lo, hi, open};
    k.set = [](C& c, const Key<C>& key, std::string_view t) {
        const std::string_view d = detail::unsigned_text(t);
        double v = 0;
        const auto [p, ec] = std::from_chars(d.data(), d.data() + d.size(), v);
        if (ec != std::errc{} || p != d.data() + d.size() || d.empty() || !std::isfinite(v))
            detail::fail(key.name, t, "a number");
        detail::at<Path...>(c) = v;
    };
    k.get = [](const C& c) { return num(detail::at<Path...>(c)); };
    k.in_range = [](const C& c, const Key<C>& key) {
        const double v = detail::at<Path...>(c);
        return std::isfinite(v) && (key.open == Open::lower ? v > key.lo : v >= key.lo) &&
               (key.open == Open::upper ? v < key.hi : v <= key.hi);
    };
    return k;
}

// An enum key; `all_values(E{})` and `to_string(E)` next to the enum list its names.
template <auto... Path>
constexpr Key<detail::root_of<Path...>> choice(std::string_view name, std::string_view help) {
    using C = detail::root_of<Path...>;
    using E = std::remove_cvref_t<decltype(detail::at<Path...>(std::declval<C&>()))>;
    Key<C> k{name, Kind::choice, "", help};
    k.choices = [] {
        std::string all;
        for (E e : all_values(E{})) all += (all.empty() ? "" : " | ") + std::string(to_string(e));
        return all;
    };
    k.set = [](C& c, const Key<C>& key, std::string_view t) {
        for (E e : all_values(E{}))
            if (t == to_string(e)) {
                detail::at<Path...>(c) = e;
                return;
            }
        detail::fail(key.name, t, "one of " + key.choices());
    };
    k.get = [](const C& c) { return std::string(to_string(detail::at<Path...>(c))); };
    k.in_range = [](const C&, const Key<C>&) { return true; };
    return k;
}

// A non-empty text key.
template <auto... Path>
constexpr Key<detail::root_of<Path...>> text(std::string_view name, std::string_view help) {
    using C = detail::root_of<Path...>;
    Key<C> k{name, Kind::text, "", help};
    k.set = [](C& c, const Key<C>& key, std::string_view t) {
        if (t.empty()) throw InputError(fmt::format("{}: must not be empty", key.name));
        detail::at<Path...>(c) = std::string(t);
    };
    k.get = [](const C& c) { return detail::at<Path...>(c); };
    k.in_range = [](const C& c, const Key<C>&) { return !detail::at<Path...>(c).empty(); };
    return k;
}

template <class C>
using Table = std::span<const Key<C>>;

template <class C>
const Key<C>* find(Table<C> table, std::string_view name) {
    for (const Key<C>& k : table)
        if (k.name == name) return &k;
    return nullptr;
}

// What a value must be, as the messages and the help say it: "an integer in [2, 4096]".
template <class C>
std::string requirement(const Key<C>& k) {
    switch (k.kind) {
        case Kind::integer:
            return "an integer in " + detail::range_text(k);
        case Kind::real:
            return "a number in " + detail::range_text(k);
        case Kind::choice:
            return "one of " + k.choices();
        case Kind::text:
            return "a non-empty text";
    }
    return "";
}

// The value's form for the CLI's `--key FORM` column: "2..4096", "[0, 1)", "a|b|c", "TEXT".
template <class C>
std::string form(const Key<C>& k) {
    switch (k.kind) {
        case Kind::integer:
            return fmt::format("{}..{}", k.int_lo, k.int_hi);
        case Kind::real:
            return detail::range_text(k);
        case Kind::choice: {
            std::string s = k.choices();
            std::string out;
            for (char ch : s)
                if (ch != ' ') out += ch;
            return out;
        }
        case Kind::text:
            return "TEXT";
    }
    return "";
}

template <class C>
std::string default_text(const Key<C>& k) {
    return k.get(C{});
}

// One help line: the row's help, its default and unit.
template <class C>
std::string help_line(const Key<C>& k) {
    return fmt::format("{} (default {}{}{})", k.help, default_text(k), k.unit.empty() ? "" : " ",
                       k.unit);
}

template <class C>
void check(const Key<C>& k, const C& c) {
    if (!k.in_range(c, k)) {
        if (k.kind == Kind::text) throw InputError(fmt::format("{}: must not be empty", k.name));
        detail::fail(k.name, k.get(c), requirement(k));
    }
}

template <class C>
void check_all(Table<C> table, const C& c) {
    for (const Key<C>& k : table) check(k, c);
}

// Markdown rows "| `key` | default | range | unit | meaning |" for the docs' key lists.
template <class C>
std::string markdown(Table<C> table) {
    auto cell = [](std::string_view text) {
        std::string out;
        for (char ch : text) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
        return out;
    };
    std::string out = "| key | default | range | unit | meaning |\n|---|---|---|---|---|\n";
    for (const Key<C>& k : table) {
        const std::string range = k.kind == Kind::integer ? "integer " + detail::range_text(k)
                                  : k.kind == Kind::real  ? detail::range_text(k)
                                  : k.kind == Kind::text  ? std::string("text")
                                                          : k.choices();
        out += fmt::format("| `{}` | `{}` | {} | {} | {} |\n", k.name, default_text(k), cell(range),
                           k.unit, cell(k.help));
    }
    return out;
}

}  // namespace keys
}  // namespace seqalloc
