#include "core/config/scenario_io.hpp"

#include <fmt/format.h>

#include <filesystem>

#include "core/config/ini.hpp"

namespace seqalloc {

namespace {

// Parses `text` into the row of `key` (either table); false when no row has that name.
bool set_row(ScenarioDef& d, const std::string& key, const std::string& text, bool check_range) {
    if (const auto* k = keys::find(scenario_table(), key)) {
        k->set(d, *k, text);
        if (check_range) keys::check(*k, static_cast<const ScenarioDef&>(d));
        return true;
    }
    if (const auto* k = keys::find(comm::comm_keys(), key)) {
        k->set(d.comm, *k, text);
        if (check_range) keys::check(*k, static_cast<const comm::CommConfig&>(d.comm));
        return true;
    }
    return false;
}

void set_or_refuse(ScenarioDef& d, const std::string& key, const std::string& text,
                   bool check_range) {
    if (!set_row(d, key, text, check_range))
        throw InputError(fmt::format("unknown scenario key '{}'", keys::escaped(key)));
}

template <class C>
void add_rows(po::options_description& desc, keys::Table<C> table) {
    for (const auto& k : table)
        desc.add_options()(std::string(k.name).c_str(),
                           po::value<std::string>()->value_name(keys::form(k)),
                           keys::help_line(k).c_str());
}

// Defaults, then the keys of the file (each in its range); not yet validated as a whole.
// `field` names the file's source in errors: "--scenario" or a campaign's "scenario =".
// `given` gets the file's keys with their lines.
ScenarioDef file_scenario(const std::string& file, const std::string& field,
                          std::vector<IniEntry>& given) {
    const std::string text = read_input_file(file, field + " " + file);
    const std::string origin = "scenario file " + file;
    const auto sections = read_ini(text, origin, "");
    if (sections.size() > 1)
        throw ini_error(origin, sections[1].line, "scenario files have no [sections]");
    ScenarioDef def = default_scenario();
    def.name = std::filesystem::path(file).stem().string();
    for (const IniEntry& e : sections[0].entries) {
        try {
            if (!set_row(def, e.key, e.value, true)) {
                std::string known;
                for (const auto& k : scenario_keys()) known += (known.empty() ? "" : ", ") + k;
                throw InputError(fmt::format("unknown scenario key '{}' (known keys: {})",
                                             keys::escaped(e.key), known));
            }
        } catch (const InputError& err) {
            throw ini_error(origin, e.line, err.what());
        }
    }
    given = sections[0].entries;
    return def;
}

// The keys of the file that have no effect in `def` (the file with what lies over it).
void refuse_ineffective_in(const std::string& file, const std::vector<IniEntry>& given,
                           const ScenarioDef& def) {
    for (const IniEntry& e : given)
        if (!key_effective(def, e.key))
            throw ini_error("scenario file " + file, e.line, ineffective_error(e.key).what());
}

}  // namespace

const std::vector<std::string>& scenario_keys() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> n;
        for (const auto& k : scenario_table()) n.emplace_back(k.name);
        for (const auto& k : comm::comm_keys()) n.emplace_back(k.name);
        return n;
    }();
    return names;
}

void add_scenario_options(po::options_description& desc) {
    desc.add_options()("scenario", po::value<std::string>()->value_name("FILE"),
                       "INI scenario file (keys as below; command-line flags override it)");
    add_rows(desc, scenario_table());
    add_rows(desc, comm::comm_keys());  // docs/protocols.md
}

std::string scenario_keys_markdown() {
    return keys::markdown(scenario_table());
}
std::string comm_keys_markdown() {
    return keys::markdown(comm::comm_keys());
}

long long parse_integer(const std::string& field, const std::string& text, long long lo,
                        long long hi) {
    long long v = 0;
    if (keys::parse_integer_text(text, v) != keys::Parsed::ok || v < lo || v > hi)
        throw InputError(fmt::format("{} = {}: must be an integer in [{}, {}]", field,
                                     keys::escaped(text), lo, hi));
    return v;
}

void set_scenario_key(ScenarioDef& d, const std::string& key, const std::string& v) {
    set_or_refuse(d, key, v, false);
}
void apply_scenario_key(ScenarioDef& d, const std::string& key, const std::string& v) {
    set_or_refuse(d, key, v, true);
}

ScenarioDef read_scenario_file(const std::string& path, const std::string& field,
                               std::vector<std::string>* given) {
    std::vector<IniEntry> entries;
    ScenarioDef def = file_scenario(path, field, entries);
    validate(def);
    if (!given) refuse_ineffective_in(path, entries, def);
    for (const IniEntry& e : entries)
        if (given) given->push_back(e.key);
    return def;
}

ScenarioDef scenario_from(const po::variables_map& cli) {
    std::vector<IniEntry> in_file;
    const bool file = cli.count("scenario") != 0;
    ScenarioDef def = file ? file_scenario(cli["scenario"].as<std::string>(), "--scenario", in_file)
                           : default_scenario();
    for (const auto& key : scenario_keys())
        if (cli.count(key)) apply_scenario_key(def, key, cli[key].as<std::string>());
    validate(def);
    // A key given where it has no effect: a flag, or a file's key the flags leave alone.
    for (const auto& key : scenario_keys())
        if (cli.count(key) && !key_effective(def, key)) throw ineffective_error(key, "--" + key);
    if (file) refuse_ineffective_in(cli["scenario"].as<std::string>(), in_file, def);
    return def;
}

}  // namespace seqalloc
