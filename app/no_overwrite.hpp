// app/no_overwrite.hpp — no command writes over a file it reads. Every command that writes a
// file (export --out, merge OUT, report --out, train --out, and any output to come) names the
// files it writes and the inputs it reads; one line and exit 2 when one is the other.
//
//   refuse_overwriting_inputs("--out", out, {out, out + ".partial"},
//                             {{"--db", db, true}});
#pragma once
#include <functional>
#include <string>
#include <vector>

namespace seqalloc::cli {

// A file a command reads, by the option that names it. For a database (`database`), its
// -wal, -shm and -journal are read too.
struct ReadPath {
    std::string field, path;
    bool database = false;
};

// Throws InputError "OUT_FIELD OUT: would write over IN_FIELD IN, which this command reads"
// when a file of `written` (what the command writes for OUT_FIELD OUT: the file, its .partial)
// is an input: the same device and inode (another name, a symlink, a hard link), or, for a file
// not there yet, the same canonical name (a database's -wal that SQLite would read).
void refuse_overwriting_inputs(const char* out_field, const std::string& out,
                               const std::vector<std::string>& written,
                               const std::vector<ReadPath>& inputs);

// The same for an output folder: refuses when `folder` is an input (or one of its -wal, -shm,
// -journal), or holds an input under a name `writes(name)` says the command writes there.
void refuse_folder_over_inputs(const char* out_field, const std::string& folder,
                               const std::function<bool(const std::string&)>& writes,
                               const std::vector<ReadPath>& inputs);

}  // namespace seqalloc::cli
