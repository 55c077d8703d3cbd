#include "core/config/ini.hpp"

#include <fmt/format.h>

#include <map>
#include <set>
#include <sstream>

#include "seqalloc/input_file.hpp"

namespace seqalloc {

namespace {

using keys::escaped;

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r");
    if (b == std::string::npos) return "";
    const auto e = s.find_last_not_of(" \t\r");
    return s.substr(b, e - b + 1);
}

// The line without its comment: `#` at the start or after a blank, or `;` at the start.
std::string content(std::string s) {
    for (std::size_t i = 0; i < s.size(); ++i)
        if (s[i] == '#' && (i == 0 || s[i - 1] == ' ' || s[i - 1] == '\t')) {
            s.resize(i);
            break;
        }
    s = trim(s);
    return !s.empty() && s[0] == ';' ? std::string() : s;
}

// The section names and, per section, its keys with their lines: a file of 10^5 sections or
// keys is checked for repeats in O(n log n), not by comparing each with all before it.
struct Seen {
    std::set<std::string> sections;
    std::vector<std::map<std::string, int>> keys{1};
};

void add_header(std::vector<IniSection>& sections, const std::string& s, int line,
                const std::string& origin, const std::string& first, Seen& seen) {
    if (s.back() != ']')
        throw ini_error(origin, line, fmt::format("'{}': a section header is [name]", escaped(s)));
    const std::string name = trim(s.substr(1, s.size() - 2));
    if (name.empty()) throw ini_error(origin, line, "empty section name");
    // A section's name is an experiment's: the text rule of every name, and no brackets ("[x]]"
    // named an experiment "x]").
    if (name.find_first_of("[]") != std::string::npos)
        throw ini_error(
            origin, line,
            fmt::format("'{}': a section header is [name], the name without brackets", escaped(s)));
    try {
        keys::require_text("section name", name);
    } catch (const InputError& err) {
        throw ini_error(origin, line, err.what());
    }
    if (name == first) {
        if (sections.size() > 1 || sections[0].line != 0)
            throw ini_error(origin, line, fmt::format("[{}] must come first and only once", first));
        sections[0].line = line;
        return;
    }
    if (!seen.sections.insert(name).second)
        throw ini_error(origin, line, fmt::format("section [{}] is given twice", escaped(name)));
    sections.push_back({name, line, {}});
    seen.keys.emplace_back();
}

void add_entry(IniSection& section, const std::string& s, int line, const std::string& origin,
               std::map<std::string, int>& keys) {
    const auto eq = s.find('=');
    if (eq == std::string::npos)
        throw ini_error(origin, line, fmt::format("'{}': expected key = value", escaped(s)));
    IniEntry e{trim(s.substr(0, eq)), trim(s.substr(eq + 1)), line};
    if (e.key.empty()) throw ini_error(origin, line, "empty key");
    const auto [at, fresh] = keys.emplace(e.key, line);
    if (!fresh)
        throw ini_error(
            origin, line,
            fmt::format("key '{}' is given twice{} (first on line {})", escaped(e.key),
                        section.name.empty() ? "" : " in [" + escaped(section.name) + "]",
                        at->second));
    section.entries.push_back(std::move(e));
}

// A NUL byte anywhere is refused, named by its key when it is in a value.
void refuse_nul(const std::string& raw, int line, const std::string& origin) {
    const auto nul = raw.find('\0');
    if (nul == std::string::npos) return;
    const auto eq = raw.find('=');
    const std::string key = eq < nul ? trim(raw.substr(0, eq)) : "";
    if (!key.empty())
        throw ini_error(origin, line,
                        fmt::format("{} = {}: must not hold a NUL byte", escaped(key),
                                    escaped(trim(raw.substr(eq + 1)))));
    throw ini_error(origin, line,
                    fmt::format("'{}': a NUL byte (is this a text file?)", escaped(trim(raw))));
}

}  // namespace

std::string read_input_file(const std::string& path, const std::string& what) {
    InputFile f = InputFile::open(path);
    if (!f.ok()) throw InputError(fmt::format("{}: {}", escaped(what), f.problem()));
    std::string text;
    if (!f.read_all(text, kMaxInputBytes)) {
        if (!f.problem().empty())
            throw InputError(fmt::format("{}: {}", escaped(what), f.problem()));
        throw InputError(fmt::format("{}: larger than {} MiB; not a scenario or campaign file",
                                     escaped(what), kMaxInputBytes >> 20));
    }
    return text;
}

InputError ini_error(const std::string& origin, int line, const std::string& what) {
    return InputError(fmt::format("{}, line {}: {}", escaped(origin, 4096), line, what));
}

std::vector<IniSection> read_ini(const std::string& text, const std::string& origin,
                                 const std::string& first) {
    std::vector<IniSection> sections{{first, 0, {}}};
    std::istringstream in(text);
    std::string raw;
    Seen seen;
    for (int line = 1; std::getline(in, raw); ++line) {
        refuse_nul(raw, line, origin);
        const std::string s = content(raw);
        if (s.empty()) continue;
        if (s.front() == '[')
            add_header(sections, s, line, origin, first, seen);
        else
            add_entry(sections.back(), s, line, origin, seen.keys.back());
    }
    return sections;
}

}  // namespace seqalloc
