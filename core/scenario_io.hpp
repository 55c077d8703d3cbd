// core/scenario_io.hpp — scenario keys as Boost.Program_options descriptions.
//
// The same descriptions parse the command line and INI scenario files, so every key
// is a flag and every flag a key. Values on the command line override the file.
//
//   po::options_description desc; add_scenario_options(desc);
//   po::variables_map vm; po::store(po::parse_command_line(argc, argv, desc), vm);
//   ScenarioDef def = scenario_from(vm);   // reads --scenario FILE underneath, validates
#pragma once
#include <boost/program_options.hpp>
#include <string>

#include "core/scenario.hpp"

namespace seqalloc {

namespace po = boost::program_options;

// Adds --scenario FILE and one option per scenario key (all as text, checked by us so
// that errors name the field and its range).
void add_scenario_options(po::options_description& desc);

// Builds and validates the scenario: defaults, then the file named by --scenario (when
// given), then the command line. Throws InputError.
ScenarioDef scenario_from(const po::variables_map& cli);

// The scenario keys only (for campaign files, which sweep over them).
const std::vector<std::string>& scenario_keys();
// Sets one key from text; throws InputError naming the key and the allowed form.
void set_scenario_key(ScenarioDef& def, const std::string& key, const std::string& value);

// Strict number parsing for the CLI and files: the whole text must be the number.
long long parse_integer(const std::string& field, const std::string& text, long long lo, long long hi);
double parse_real(const std::string& field, const std::string& text);

}  // namespace seqalloc
