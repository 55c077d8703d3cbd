#include "core/config/ini.hpp"

#include <fmt/format.h>

#include <sstream>

namespace seqalloc {

namespace {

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

void add_header(std::vector<IniSection>& sections, const std::string& s, int line,
                const std::string& origin, const std::string& first) {
    if (s.back() != ']')
        throw ini_error(origin, line, fmt::format("'{}': a section header is [name]", s));
    const std::string name = trim(s.substr(1, s.size() - 2));
    if (name.empty()) throw ini_error(origin, line, "empty section name");
    if (name == first) {
        if (sections.size() > 1 || sections[0].line != 0)
            throw ini_error(origin, line, fmt::format("[{}] must come first and only once", first));
        sections[0].line = line;
        return;
    }
    for (const auto& sec : sections)
        if (sec.name == name)
            throw ini_error(origin, line, fmt::format("section [{}] is given twice", name));
    sections.push_back({name, line, {}});
}

void add_entry(IniSection& section, const std::string& s, int line, const std::string& origin) {
    const auto eq = s.find('=');
    if (eq == std::string::npos)
        throw ini_error(origin, line, fmt::format("'{}': expected key = value", s));
    IniEntry e{trim(s.substr(0, eq)), trim(s.substr(eq + 1)), line};
    if (e.key.empty()) throw ini_error(origin, line, "empty key");
    for (const auto& o : section.entries)
        if (o.key == e.key)
            throw ini_error(
                origin, line,
                fmt::format("key '{}' is given twice{} (first on line {})", e.key,
                            section.name.empty() ? "" : " in [" + section.name + "]", o.line));
    section.entries.push_back(std::move(e));
}

}  // namespace

InputError ini_error(const std::string& origin, int line, const std::string& what) {
    return InputError(fmt::format("{}, line {}: {}", origin, line, what));
}

std::vector<IniSection> read_ini(const std::string& text, const std::string& origin,
                                 const std::string& first) {
    std::vector<IniSection> sections{{first, 0, {}}};
    std::istringstream in(text);
    std::string raw;
    for (int line = 1; std::getline(in, raw); ++line) {
        const std::string s = content(raw);
        if (s.empty()) continue;
        if (s.front() == '[')
            add_header(sections, s, line, origin, first);
        else
            add_entry(sections.back(), s, line, origin);
    }
    return sections;
}

}  // namespace seqalloc
