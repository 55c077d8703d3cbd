// core/config/scenario_io.hpp — scenario keys on the command line and in INI scenario files.
//
// The key tables (scenario_table(), comm::comm_keys()) give every key its flag, its help
// line (help, range, default, unit) and its parser, so every key is a flag and every flag
// a key. Defaults, then the file, then the command line, each applied once.
//
//   po::options_description desc; add_scenario_options(desc);
//   po::variables_map vm; po::store(po::parse_command_line(argc, argv, desc), vm);
//   ScenarioDef def = scenario_from(vm);   // reads --scenario FILE underneath, validates
#pragma once
#include <boost/program_options.hpp>
#include <string>

#include "core/config/scenario.hpp"

namespace seqalloc {

namespace po = boost::program_options;

// Adds --scenario FILE and one option per scenario key (all as text, checked by us so
// that errors name the field and its range).
void add_scenario_options(po::options_description& desc);

// Builds and validates the scenario: defaults, then the file named by --scenario (when
// given), then the command line. Throws InputError.
ScenarioDef scenario_from(const po::variables_map& cli);

// A scenario file over the defaults (its name defaults to the file's stem), validated.
// `field` names where the path came from in errors ("--scenario x.ini: no such file").
// A key of the file without an effect is refused (ineffective_error), unless `given` is
// passed: then it gets the file's keys, for the caller to check once its own keys lie over
// the file (refuse_ineffective).
ScenarioDef read_scenario_file(const std::string& path, const std::string& field = "--scenario",
                               std::vector<std::string>* given = nullptr);

// Every scenario key: the scenario's own, then the communication keys.
const std::vector<std::string>& scenario_keys();
// Sets one key from text (integers are range-checked here, reals by validate()); throws
// InputError naming the key and the allowed form.
void set_scenario_key(ScenarioDef& def, const std::string& key, const std::string& value);
// set_scenario_key, then that key's range.
void apply_scenario_key(ScenarioDef& def, const std::string& key, const std::string& value);

// The key lists of the docs (docs/model.md, docs/protocols.md) as Markdown tables.
std::string scenario_keys_markdown();
std::string comm_keys_markdown();

// Strict number parsing for the CLI and files: the whole text must be the number, in the one
// syntax of the key tables (keys::decimal_syntax).
long long parse_integer(const std::string& field, const std::string& text, long long lo,
                        long long hi);

}  // namespace seqalloc
