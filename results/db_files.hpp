// results/db_files.hpp — how every command meets a results database file: names SQLite would
// read as something else than a file are refused, reading works in a folder one cannot write,
// and a damaged file is named before anything trusts it (docs/results.md, "Opening a database").
//
//   check_db_name(path, "--db");                 // ":memory:", "file:..." -> InputError
//   auto db = open_read_only(path);              // read-only; immutable where that is safe
//   check_sound(*db, path);                      // PRAGMA quick_check -> SQLite::Exception
#pragma once
#include <memory>
#include <string>

namespace SQLite {
class Database;
class Exception;
}  // namespace SQLite

namespace seqalloc {

// Refuses (InputError "FIELD PATH: ...") a name SQLite does not read as a plain file: "",
// ":memory:" (a database that keeps nothing) and every "file:" URI (mode=memory, vfs=...,
// immutable=...): a results database is a file, named as one (./file:x for a file of that name).
void check_db_name(const std::string& path, const char* field = "--db");

// Whether an existing WAL-mode `path` must be read immutable: its -shm is missing and cannot be
// made (its folder is not writable by this user). Throws SQLite::Exception (SQLITE_CANTOPEN,
// naming the file) when its -wal holds commits that reading immutable would not see.
bool read_immutable(const std::string& path);
// The URI that opens `path` read-only (immutable when read_immutable), for ATTACH on a
// connection opened with SQLITE_OPEN_URI.
std::string read_only_uri(const std::string& path);
// Opens an existing `path` read-only as read_only_uri says, with the 10 s busy timeout.
std::unique_ptr<SQLite::Database> open_read_only(const std::string& path);

// PRAGMA quick_check of `schema` on `db`: throws SQLite::Exception (SQLITE_CORRUPT, exit 3)
// "PATH: damaged database (quick_check: FIRST PROBLEM)" when it finds any. Reads every page
// (about 0.1 s per 100,000 runs; docs/results.md).
void check_sound(SQLite::Database& db, const std::string& path, const std::string& schema = "main");

// Called in the handler of `e`, met opening `path`: rethrows a file that is not a database
// (SQLITE_NOTADB) as std::runtime_error "PATH: ..." (the caller's bad input), anything else
// (damaged, read-only, locked, unreadable) as SQLite::Exception naming the file once (a
// database error).
[[noreturn]] void rethrow_naming(const SQLite::Exception& e, const std::string& path);

}  // namespace seqalloc
