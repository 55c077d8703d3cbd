// app/moments.hpp — running mean and sample standard deviation for the report's tables.
#pragma once
#include <algorithm>
#include <cmath>

namespace seqalloc::cli {

struct Moments {
    long long n = 0;
    double sum = 0, sq = 0;
    void add(double x) {
        ++n;
        sum += x;
        sq += x * x;
    }
    double mean() const { return n ? sum / static_cast<double>(n) : 0.0; }
    double sd() const {  // sample standard deviation, 0 below two values
        if (n < 2) return 0.0;
        const double m = mean();
        return std::sqrt(
            std::max(0.0, (sq - static_cast<double>(n) * m * m) / static_cast<double>(n - 1)));
    }
};

// What a row of runs paired with other runs on the same pipelines says (FailureRow, ScalingRow):
// over `t`, the runs' completion times, mean and sd; over `d`, the differences to the paired
// runs, how many, their mean and sd; over `base`, the paired runs' mean.
template <class Row>
void set_paired(Row& row, const Moments& t, const Moments& d, const Moments& base) {
    row.mean = t.mean();
    row.sd = t.sd();
    row.paired = d.n;
    row.base_mean = base.mean();
    row.diff = d.mean();
    row.diff_sd = d.sd();
}

}  // namespace seqalloc::cli
