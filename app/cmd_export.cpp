// seqalloc export — every run of a results database as one wide table (CSV or JSON lines).
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.hpp"
#include "app/no_overwrite.hpp"
#include "core/base/key_table.hpp"
#include "results/wide_table.hpp"

namespace seqalloc::cli {

namespace {

// RFC 4180: a field with a comma, a quote or a line break is quoted, quotes doubled.
std::string csv_field(const std::string& s) {
    if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
    std::string out = "\"";
    for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
}

// A REAL as the shortest text that reads back as the same double, always with a decimal point
// or an exponent (6.0, not 6), so that readers keep it a real; not finite: "" (NULL).
std::string real_text(double d) {
    if (!std::isfinite(d)) return {};
    std::string s = fmt::format("{}", d);
    if (s.find_first_of(".e") == std::string::npos) s += ".0";
    return s;
}

std::string csv_value(const WideValue& v) {
    if (std::holds_alternative<std::int64_t>(v)) return std::to_string(std::get<std::int64_t>(v));
    if (std::holds_alternative<double>(v)) return real_text(std::get<double>(v));
    if (std::holds_alternative<std::string>(v)) {
        const auto& s = std::get<std::string>(v);
        return s.empty() ? "\"\"" : csv_field(s);  // '' is "", NULL an empty field
    }
    return {};  // NULL: an empty field
}

std::string json_value(const WideValue& v) {
    if (std::holds_alternative<std::int64_t>(v)) return std::to_string(std::get<std::int64_t>(v));
    if (std::holds_alternative<double>(v)) {
        const std::string s = real_text(std::get<double>(v));
        return s.empty() ? "null" : s;
    }
    if (std::holds_alternative<std::string>(v))
        return nlohmann::json(std::get<std::string>(v))
            .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    return "null";
}

// One row: CSV fields, or a JSON object keyed by the column names (JSON lines).
void write_row(std::ostream& os, bool csv, const WideColumns& names, const WideRow& row) {
    if (csv) {
        for (std::size_t i = 0; i < row.size(); ++i) os << (i ? "," : "") << csv_value(row[i]);
        os << "\r\n";
        return;
    }
    // Written field by field: nlohmann's own float text is not always the shortest exact one.
    os << '{';
    for (std::size_t i = 0; i < row.size(); ++i)
        os << (i ? "," : "")
           << nlohmann::json(names[i]).dump(-1, ' ', false,
                                            nlohmann::json::error_handler_t::replace)
           << ':' << json_value(row[i]);
    os << "}\n";
}

// --out (written as PARTIAL, then renamed) is a file in a folder that exists, and not --db.
void check_out(const std::string& out, const std::string& partial, const std::string& db) {
    require_folder_of(out, "--out");
    std::error_code ec;
    if (std::filesystem::is_directory(out, ec))
        throw InputError(
            fmt::format("--out {}: is a folder; name the file to write", keys::escaped(out)));
    refuse_overwriting_inputs("--out", out, {out, partial}, {{"--db", db, true}});
}

}  // namespace

int cmd_export(const std::vector<std::string>& args) {
    po::options_description desc("export options");
    // clang-format off
    desc.add_options()
        ("db", po::value<std::string>()->default_value("results/seqalloc.db"), "results database (read only)")
        ("format", po::value<std::string>()->default_value("csv"), "csv | jsonl (one JSON object a line)")
        ("campaign", po::value<std::string>()->default_value(""),
         "only the runs of this campaign (campaign file name, or the name of a `seqalloc run`'s campaign row)")
        ("where", po::value<std::string>()->default_value(""),
         "only the runs for which this SQL condition over the columns holds, e.g. \"policy = 'dqn'\"")
        ("out", po::value<std::string>(), "output file (- for stdout); written whole or not at all");
    // clang-format on
    po::variables_map vm;
    if (parse_or_help(
            args, desc, vm,
            "seqalloc export --db F --format csv|jsonl [--campaign NAME] [--where SQL] --out FILE",
            "One row per run: the run columns, every parameter, every scalar and every lower\n"
            "bound (bound_<name>) as a column, typed as stored (docs/results.md). The same\n"
            "table as seqalloc.read_results in Python. The file is written to FILE.partial and\n"
            "renamed when complete."))
        return kExitOk;
    const std::string format = vm["format"].as<std::string>();
    if (format != "csv" && format != "jsonl")
        throw InputError(fmt::format("--format {}: must be csv or jsonl", keys::escaped(format)));
    if (!vm.count("out")) throw InputError("--out: required (a file, or - for stdout)");
    const std::string out = vm["out"].as<std::string>();
    if (out.empty()) throw InputError("--out: must name a file (or - for stdout)");
    const std::string db = vm["db"].as<std::string>();
    const std::string partial = out + ".partial";
    if (out != "-") check_out(out, partial, db);
    WideQuery query;
    query.campaign = vm["campaign"].as<std::string>();
    query.where = vm["where"].as<std::string>();

    std::ofstream file;
    if (out != "-") {
        file.open(partial, std::ios::binary | std::ios::trunc);
        if (!file) throw InputError(fmt::format("--out {}: cannot be written", keys::escaped(out)));
    }
    std::ostream& os = out == "-" ? std::cout : file;
    WideColumns names;
    std::size_t rows = 0;
    try {
        for_each_wide_row(
            db, query,
            [&](const WideColumns& cols) {
                names = cols;
                if (format != "csv") return;
                for (std::size_t i = 0; i < cols.size(); ++i)
                    os << (i ? "," : "") << csv_field(cols[i]);
                os << "\r\n";
            },
            [&](const WideRow& row) {
                ++rows;
                write_row(os, format == "csv", names, row);
            });
        os.flush();
        if (!os)
            throw InputError(
                fmt::format("--out {}: write failed (disk full?)", keys::escaped(out)));
    } catch (...) {
        if (out != "-") {
            file.close();
            std::error_code ec;
            std::filesystem::remove(partial, ec);
        }
        throw;
    }
    if (out != "-") {
        file.close();
        std::filesystem::rename(partial, out);
        std::cerr << fmt::format("exported {} runs, {} columns to {}\n", rows, names.size(),
                                 keys::escaped(out));
    }
    return kExitOk;
}

}  // namespace seqalloc::cli
