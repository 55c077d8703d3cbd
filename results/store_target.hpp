// results/store_target.hpp — the results database a command writes, and the output files it
// names: checked before anything is written (read only), then opened.
//
//   check_store_target(path);        // InputError: a folder, a missing folder, not a database
//   auto store = open_store(path);   // creates it; its folder must exist
#pragma once
#include <memory>
#include <string>

namespace seqalloc {

class ResultStore;

// Refuses (InputError "`field` PATH: the folder F does not exist") an output file whose folder
// is missing or not a folder: outputs never create folders, so a mistyped folder is an error,
// not a new tree.
void require_folder_of(const std::string& path, const char* field);

// Refuses (InputError naming `field`) what cannot become the results database, reading only:
// an empty name, a folder, a file in a folder that does not exist, a file that is not a
// seqalloc database of this schema version.
void check_store_target(const std::string& path, const char* field = "--db");
// Opens (creates) the results database; its folder must exist (InputError otherwise).
std::unique_ptr<ResultStore> open_store(const std::string& path, const char* field = "--db");

}  // namespace seqalloc
