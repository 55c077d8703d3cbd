// core/base/key_table.hpp — configuration keys as one table per config struct.
//
// A row names a key, the member it sets (a path of member pointers), its range, unit and
// help; the default is the member's value in a default-constructed struct. From the rows
// come the parsers of the CLI, of scenario and campaign files, the range checks and their
// messages, the stored parameters (run_param) and the help and docs key lists, so a key is
// written once. Header-only and free of kernel types so that the communication library
// (core/world/comm) and the kernel's scenario (core/) share it without a dependency cycle.
//
//   constexpr keys::Key<Cfg> kRows[] = {
//       keys::integer<&Cfg::robots>("robots", 2, 4096, "", "n_r, number of robots"),
//       keys::real<&Cfg::p_leak>("p_leak", 0.0, 1.0, "", "probability that a segment leaks"),
//   };
//   keys::set(*keys::find<Cfg>(kRows, "robots"), cfg, "7");  // parses; throws InputError
//   keys::check_all<Cfg>(kRows, cfg);  // "robots = 1: must be an integer in [2, 4096]"
#pragma once
#include <fmt/format.h>

#include <algorithm>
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
    // Where the key has an effect: `when` says it ("comm != ideal"), `applies` tests it
    // (nullptr: always). A key the user gives where it has none is refused (effective()).
    std::string_view when = {};
    bool (*applies)(const Config&) = nullptr;
};

// The row with the condition under which it has an effect:
//   keys::only(keys::real<&C::loss_rate>(...), "loss_model != none",
//              [](const C& c) { return c.loss_model != LossModel::none; })
template <class C>
constexpr Key<C> only(Key<C> k, std::string_view when, bool (*applies)(const C&)) {
    k.when = when;
    k.applies = applies;
    return k;
}

// Whether the row has an effect in `c` (its condition holds, or it has none).
template <class C>
bool effective(const Key<C>& k, const C& c) {
    return k.applies == nullptr || k.applies(c);
}

// User text as a one-line message may quote it: control characters, bytes that are not
// UTF-8 and the Unicode line breaks and direction overrides become \xHH, so an error never
// prints raw binary, never breaks its line and never rearranges the terminal. Printable ASCII
// and other UTF-8 pass unchanged, so escaping twice changes nothing (a backslash is kept).
namespace detail {
// The length of the valid, printable UTF-8 sequence at the start of `s` (0 if there is none).
inline std::size_t utf8_printable(std::string_view s) {
    const auto b = [&](std::size_t i) { return static_cast<unsigned char>(s[i]); };
    const unsigned char c = b(0);
    const std::size_t n = c >= 0xc2 && c <= 0xdf   ? 2
                          : c >= 0xe0 && c <= 0xef ? 3
                          : c >= 0xf0 && c <= 0xf4 ? 4
                                                   : 0;
    if (n == 0 || s.size() < n) return 0;
    char32_t cp = c & (n == 2 ? 0x1f : n == 3 ? 0x0f : 0x07);
    for (std::size_t i = 1; i < n; ++i) {
        if ((b(i) & 0xc0) != 0x80) return 0;
        cp = (cp << 6) | (b(i) & 0x3f);
    }
    const char32_t min[] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < min[n] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return 0;  // overlong
    if (cp < 0xa0 || cp == 0x2028 || cp == 0x2029 || (cp >= 0x202a && cp <= 0x202e) ||
        (cp >= 0x2066 && cp <= 0x2069))
        return 0;  // C1 controls, line and paragraph separators, direction overrides
    return n;
}
}  // namespace detail

// At most `limit` bytes of `s` are shown, then "...": a message stays readable when the text
// it quotes is a megabyte-long line.
inline std::string escaped(std::string_view s, std::size_t limit = 160) {
    std::string out;
    out.reserve(std::min(s.size(), limit));
    for (std::size_t i = 0; i < s.size();) {
        if (i >= limit) {
            out += "...";
            break;
        }
        const auto c = static_cast<unsigned char>(s[i]);
        if (c >= 0x20 && c < 0x7f) {
            out += s[i++];
        } else if (const std::size_t n = c < 0x80 ? 0 : detail::utf8_printable(s.substr(i))) {
            out.append(s.substr(i, n));
            i += n;
        } else {
            out += fmt::format("\\x{:02x}", c);
            ++i;
        }
    }
    return out;
}

// The one number syntax of keys, flags and files: an optional sign and decimal digits; a real
// may add a fraction and an exponent ("-1", "+2.5", ".5", "1e-3"). No hex, inf, nan, blanks
// or other garbage, whatever std::from_chars or strtod would take.
inline bool decimal_syntax(std::string_view t, bool real) {
    std::size_t i = 0;
    const auto sign = [&] { i += i < t.size() && (t[i] == '+' || t[i] == '-'); };
    const auto digits = [&] {
        const std::size_t from = i;
        while (i < t.size() && t[i] >= '0' && t[i] <= '9') ++i;
        return i - from;
    };
    sign();
    std::size_t n = digits();
    if (real && i < t.size() && t[i] == '.') {
        ++i;
        n += digits();
    }
    if (n == 0) return false;
    if (real && i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
        ++i;
        sign();
        if (digits() == 0) return false;
    }
    return i == t.size();
}

enum class Parsed : std::uint8_t { ok, syntax, out_of_range };

// The whole text as a decimal integer (decimal_syntax); out_of_range beyond long long.
inline Parsed parse_integer_text(std::string_view t, long long& v) {
    if (!decimal_syntax(t, false)) return Parsed::syntax;
    if (t[0] == '+') t.remove_prefix(1);  // from_chars takes no '+'
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    return ec == std::errc{} && p == t.data() + t.size() ? Parsed::ok : Parsed::out_of_range;
}

// The whole text as a finite decimal real (decimal_syntax); out_of_range beyond a double's.
inline Parsed parse_real_text(std::string_view t, double& v) {
    if (!decimal_syntax(t, true)) return Parsed::syntax;
    if (t[0] == '+') t.remove_prefix(1);
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    return ec == std::errc{} && p == t.data() + t.size() && std::isfinite(v) ? Parsed::ok
                                                                             : Parsed::out_of_range;
}

// The first control character of a text (NUL, \x01..\x1f, DEL), or npos.
inline std::size_t control_at(std::string_view t) {
    for (std::size_t i = 0; i < t.size(); ++i)
        if (static_cast<unsigned char>(t[i]) < 0x20 || t[i] == 0x7f) return i;
    return std::string_view::npos;
}
// The first byte that does not start printable UTF-8 (a byte that is not UTF-8, a C1 control,
// a line separator or direction override), npos when there is none.
inline std::size_t non_utf8_at(std::string_view t) {
    for (std::size_t i = 0; i < t.size();) {
        if (static_cast<unsigned char>(t[i]) < 0x80) {
            ++i;
            continue;
        }
        const std::size_t n = detail::utf8_printable(t.substr(i));
        if (n == 0) return i;
        i += n;
    }
    return std::string_view::npos;
}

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
    throw InputError(fmt::format("{} = {}: must be {}", key, escaped(text), what));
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
        long long v = 0;
        if (parse_integer_text(t, v) != Parsed::ok || v < key.int_lo || v > key.int_hi)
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
        double v = 0;
        if (parse_real_text(t, v) != Parsed::ok)
            detail::fail(key.name, t, "a number in " + detail::range_text(key));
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

// The one rule of every text and name (text keys, campaign and experiment names): not empty,
// no control characters, printable UTF-8 (no direction overrides); InputError naming `field`.
inline void require_text(std::string_view field, std::string_view t) {
    if (t.empty()) throw InputError(fmt::format("{}: must not be empty", field));
    if (control_at(t) != std::string_view::npos)
        detail::fail(field, t, "a text without control characters");
    if (non_utf8_at(t) != std::string_view::npos)  // stored, printed and exported as text
        detail::fail(field, t, "printable UTF-8 text");
}

// A non-empty text key without control characters: a NUL would cut the text short where it
// meets C strings (paths, plugins), a line break would split the messages that quote it; and
// printable UTF-8, as it is stored, exported (JSON) and read back as text.
template <auto... Path>
constexpr Key<detail::root_of<Path...>> text(std::string_view name, std::string_view help) {
    using C = detail::root_of<Path...>;
    Key<C> k{name, Kind::text, "", help};
    k.set = [](C& c, const Key<C>& key, std::string_view t) {
        require_text(key.name, t);
        detail::at<Path...>(c) = std::string(t);
    };
    k.get = [](const C& c) { return detail::at<Path...>(c); };
    k.in_range = [](const C& c, const Key<C>&) {
        const std::string& t = detail::at<Path...>(c);
        return !t.empty() && control_at(t) == std::string_view::npos &&
               non_utf8_at(t) == std::string_view::npos;
    };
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
            return "a non-empty text without control characters";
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

// One help line: the row's help, its default and unit, and where it has an effect.
template <class C>
std::string help_line(const Key<C>& k) {
    return fmt::format("{} (default {}{}{}){}{}", k.help, default_text(k),
                       k.unit.empty() ? "" : " ", k.unit, k.when.empty() ? "" : "; only when ",
                       k.when);
}

template <class C>
void check(const Key<C>& k, const C& c) {
    if (!k.in_range(c, k)) {
        if (k.kind == Kind::text && k.get(c).empty())
            throw InputError(fmt::format("{}: must not be empty", k.name));
        detail::fail(k.name, k.get(c), requirement(k));
    }
}

template <class C>
void check_all(Table<C> table, const C& c) {
    for (const Key<C>& k : table) check(k, c);
}

// Markdown rows "| `key` | default | range | unit | applies when | meaning |" for the docs' key
// lists ("always" where the row has no condition).
template <class C>
std::string markdown(Table<C> table) {
    auto cell = [](std::string_view text) {
        std::string out;
        for (char ch : text) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
        return out;
    };
    std::string out =
        "| key | default | range | unit | applies when | meaning |\n|---|---|---|---|---|---|\n";
    for (const Key<C>& k : table) {
        const std::string range = k.kind == Kind::integer ? "integer " + detail::range_text(k)
                                  : k.kind == Kind::real  ? detail::range_text(k)
                                  : k.kind == Kind::text  ? std::string("text")
                                                          : k.choices();
        out += fmt::format("| `{}` | `{}` | {} | {} | {} | {} |\n", k.name, default_text(k),
                           cell(range), k.unit, k.when.empty() ? "always" : cell(k.when),
                           cell(k.help));
    }
    return out;
}

}  // namespace keys
}  // namespace seqalloc
