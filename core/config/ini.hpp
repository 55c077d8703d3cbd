// core/config/ini.hpp — the one INI reader of scenario and campaign files.
//
// `key = value` lines, `[section]` headers, comments (a line starting with `#` or `;`, or
// ` #` after a value); every entry keeps its line so that errors can name it. A key given
// twice in one section is an error, and so is a NUL byte anywhere (it would cut a value short
// where it meets a C string). Errors quote the file's text escaped (keys::escaped).
//
//   const auto sections = read_ini(text, "campaign file paper.ini", "campaign");
//   for (const IniSection& s : sections) for (const IniEntry& e : s.entries) ...
#pragma once
#include <string>
#include <vector>

#include "core/base/key_table.hpp"

namespace seqalloc {

struct IniEntry {
    std::string key, value;
    int line = 0;
};

struct IniSection {
    std::string name;
    int line = 0;  // of its header; 0 for the entries before any header
    std::vector<IniEntry> entries;
};

// Sections in file order. The entries before the first header form a section named `first`
// (line 0); a header `[first]` may open the file once and names that same section. Errors
// read "`origin`, line N: ..." (InputError).
std::vector<IniSection> read_ini(const std::string& text, const std::string& origin,
                                 const std::string& first);

// The error "`origin`, line N: what".
InputError ini_error(const std::string& origin, int line, const std::string& what);

// The whole of a scenario or campaign file. Throws InputError "`what`: ..." (e.g. what =
// "--scenario x.ini") for a missing or unreadable file, anything but a regular file (a folder
// would read as an empty file: the defaults under the folder's name; a FIFO would block
// forever; InputFile) and a file over kMaxInputBytes.
inline constexpr std::size_t kMaxInputBytes = 16u << 20;
std::string read_input_file(const std::string& path, const std::string& what);

}  // namespace seqalloc
