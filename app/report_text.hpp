// app/report_text.hpp — what every section of `seqalloc report` writes alike: database text
// in a Markdown table or a data-file comment, and the order of the policies.
//
//   md += fmt::format("| {} | {} |\n", report_cell(row.scenario), row.robots);
//   std::sort(..., [](auto& a, auto& b) { return policy_rank(a.policy) < policy_rank(b.policy); });
#pragma once
#include <string>

namespace seqalloc::cli {

// Database text on one line without column breaks: control characters become '?', '|' '/'.
inline std::string report_cell(const std::string& s) {
    std::string out;
    for (const char ch : s) {
        const auto c = static_cast<unsigned char>(ch);
        out += c < 0x20 || c == 0x7f ? '?' : ch == '|' ? '/' : ch;
    }
    return out;
}

// The report's order of policies: greedy, dqn, rollout, then the others (3).
inline int policy_rank(const std::string& policy) {
    if (policy == "greedy") return 0;
    if (policy == "dqn") return 1;
    if (policy == "rollout") return 2;
    return 3;
}

}  // namespace seqalloc::cli
