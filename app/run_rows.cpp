#include "app/run_rows.hpp"

#include <fmt/format.h>

#include <stdexcept>
#include <type_traits>

namespace seqalloc::cli {

namespace {

struct RunColumn {
    const char* name;
    const char* type;  // as version 2's `run` table declares it
    bool in_setup;     // a column of setup (not run_data) from version 3 on
    RunMember member;
};

// The columns of `run`, in table order (results/schema.sql, the view `run`).
const RunColumn kRunColumns[] = {
    {"run_id", "INTEGER PRIMARY KEY", false, &RunRow::run_id},
    {"campaign_id", "INTEGER", false, &RunRow::campaign_id},
    {"run_number", "INTEGER", false, &RunRow::run_number},
    {"seed", "INTEGER", true, &RunRow::seed},
    {"scenario", "TEXT", true, &RunRow::scenario},
    {"scenario_hash", "TEXT", true, &RunRow::scenario_hash},
    {"robots", "INTEGER", true, &RunRow::robots},
    {"policy", "TEXT", true, &RunRow::policy},
    {"policy_version", "TEXT", true, &RunRow::policy_version},
    {"policy_sha256", "TEXT", true, &RunRow::policy_sha256},
    {"policy_config", "TEXT", true, &RunRow::policy_config},
    {"status", "TEXT", false, &RunRow::status},
    {"completion_time", "REAL", false, &RunRow::completion_time},
    {"wait_steps", "REAL", false, &RunRow::wait_steps},
    {"events", "INTEGER", false, &RunRow::events},
    {"decisions", "INTEGER", false, &RunRow::decisions},
    {"invalid_actions", "INTEGER", false, &RunRow::invalid_actions},
    {"trace_hash", "TEXT", false, &RunRow::trace_hash},
    {"wall_time", "REAL", false, &RunRow::wall_time},
};

std::size_t column_index(const RunMember& m) {
    for (std::size_t i = 0; i < std::size(kRunColumns); ++i)
        if (kRunColumns[i].member == m) return i;
    throw std::logic_error("RunRowReader: not a column of run");
}

void fill(RunRow& row, const RunMember& member, const SQLite::Column& c) {
    std::visit(
        [&](auto m) {
            auto& field = row.*m;
            using T = std::remove_reference_t<decltype(field)>;
            if constexpr (std::is_same_v<T, std::string>)
                field = c.getString();
            else if constexpr (std::is_same_v<T, double>)
                field = c.getDouble();
            else if constexpr (std::is_same_v<T, int>)
                field = c.getInt();
            else
                field = c.getInt64();
        },
        member);
}

}  // namespace

std::string run_column_list() {
    std::string out;
    for (const RunColumn& c : kRunColumns)
        out += fmt::format("{}{}", out.empty() ? "" : ", ", c.name);
    return out;
}

std::string run_table_sql(const std::string& name) {
    std::string cols;
    for (const RunColumn& c : kRunColumns)
        cols += fmt::format("{}{} {}", cols.empty() ? "" : ", ", c.name, c.type);
    return fmt::format("CREATE TABLE {} ({});", name, cols);
}

RunRowReader::RunRowReader(std::initializer_list<RunMember> columns, std::vector<Extra> extras)
    : extras_(std::move(extras)) {
    for (const RunMember& m : columns) {
        const std::size_t i = column_index(m);
        for (std::size_t j : columns_)
            if (j == i)
                throw std::logic_error(
                    fmt::format("RunRowReader: column {} named twice", kRunColumns[i].name));
        columns_.push_back(i);
    }
}

std::string RunRowReader::list(const std::string& run, const std::string& setup, bool named) const {
    std::string out;
    for (std::size_t i : columns_) {
        const RunColumn& c = kRunColumns[i];
        out += fmt::format("{}{}.{}", out.empty() ? "" : ", ",
                           c.in_setup && !setup.empty() ? setup : run, c.name);
        if (named) out += fmt::format(" AS {}", c.name);
    }
    if (named)
        for (const Extra& e : extras_)
            out += fmt::format("{}{} AS {}", out.empty() ? "" : ", ", e.sql, e.name);
    return out;
}

std::string RunRowReader::select(const std::string& run, const std::string& setup) const {
    return list(run, setup, true);
}

std::string RunRowReader::columns(const std::string& run, const std::string& setup) const {
    return list(run, setup, false);
}

RunRow RunRowReader::read(const SQLite::Statement& q) const {
    RunRow row;
    for (std::size_t k = 0; k < columns_.size(); ++k)
        fill(row, kRunColumns[columns_[k]].member, q.getColumn(static_cast<int>(k)));
    return row;
}

SQLite::Column RunRowReader::extra(const SQLite::Statement& q, std::string_view name) const {
    for (std::size_t k = 0; k < extras_.size(); ++k)
        if (extras_[k].name == name) return q.getColumn(static_cast<int>(columns_.size() + k));
    throw std::logic_error(fmt::format("RunRowReader: no extra column {}", name));
}

}  // namespace seqalloc::cli
