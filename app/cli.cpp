#include "app/cli.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/base/key_table.hpp"
#include "core/config/ini.hpp"
#include "seqalloc/input_file.hpp"

namespace seqalloc::cli {

std::string& command_line() {
    static std::string line;
    return line;
}

void print_json(const nlohmann::json& j) {
    std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
}

double now_seconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

bool parse_or_help(const std::vector<std::string>& args, const po::options_description& desc,
                   po::variables_map& vm, const char* usage, const char* details,
                   const po::options_description* hidden,
                   const po::positional_options_description* positional) {
    for (const auto& a : args) {
        if (a == "--help" || a == "-h") {
            std::cout << "usage: " << usage << "\n\n";
            if (details) std::cout << details << "\n\n";
            std::cout << desc << "\n" << kExitCodesHelp << "\n";
            return true;
        }
        if (a == "--version") {
            std::cout << "seqalloc " << SEQALLOC_VERSION_STRING << "\n";
            return true;
        }
    }
    po::options_description all;
    all.add(desc);
    if (hidden) all.add(*hidden);
    // Whole flag names only: an abbreviation that happens to match today may mean another
    // flag tomorrow (`--robot 7`), and a flag is also a scenario key stored with every run.
    const int style =
        po::command_line_style::default_style & ~po::command_line_style::allow_guessing;
    po::command_line_parser parser(args);
    parser.options(all).style(style);
    // Without a positional description every bare word is an error, not silently dropped.
    const po::positional_options_description none;
    parser.positional(positional ? *positional : none);
    try {
        po::store(parser.run(), vm);
    } catch (const po::too_many_positional_options_error&) {
        // Boost does not say which word; parsed without positions, the bare words are numbered.
        po::command_line_parser again(args);
        again.options(all).style(style);
        const int taken = static_cast<int>(positional ? positional->max_total_count() : 0);
        for (const po::option& o : again.run().options)
            if (o.position_key == taken && !o.value.empty())
                throw InputError(fmt::format(
                    "'{}': a positional argument this command does not take (see --help)",
                    keys::escaped(o.value[0])));
        throw;
    }
    po::notify(vm);
    return false;
}

std::string read_file(const std::string& path) {
    InputFile f = InputFile::open(path);  // a FIFO or a device would never end
    std::string text;
    if (!f.ok() || !f.read_all(text, kMaxInputBytes)) return "";
    return text;
}

Progress::Progress(const char* what, std::size_t total, bool enabled)
    : what_(what),
      total_(total),
      enabled_(enabled),
      tty_(isatty(STDERR_FILENO) != 0),
      start_(now_seconds()) {}

void Progress::update(std::size_t done) {
    if (!enabled_ || total_ == 0) return;
    const double t = now_seconds();
    if (tty_) {
        if (done != total_ && t - last_ < 0.2) return;
        last_ = t;
        const double rate = done / std::max(1e-9, t - start_);
        const double eta = rate > 0 ? (total_ - done) / rate : 0;
        std::fprintf(stderr, "\r%s %zu/%zu  %.0f/s  ETA %.0fs   ", what_, done, total_, rate, eta);
        std::fflush(stderr);
    } else {
        const std::size_t decile = done * 10 / total_;
        if (decile == last_decile_ || t - start_ < 2.0) return;
        last_decile_ = decile;
        std::fprintf(stderr, "%s %zu/%zu (%.0f%%) after %.1fs\n", what_, done, total_,
                     100.0 * done / total_, t - start_);
    }
}

void Progress::finish() {
    if (enabled_ && tty_ && last_ >= 0) std::fprintf(stderr, "\n");
}

}  // namespace seqalloc::cli
