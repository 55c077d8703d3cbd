// app/rounding.hpp — the one rounding rule of printed bounds (and the report's numbers).
//
//   fmt::format("{:.1f}", tenths(b.dqn))   // 1682.55 (2 robots, case 1) prints 1682.6
//
// One decimal, half away from zero, on the decimal the computation means: the value is held
// in binary (1682.55 as 1682.54999999999995...), so {:.1f} alone rounds such ties down or up by
// accident of representation. tenths() first reads the value to 12 significant digits, which
// drops that noise, then rounds half away from zero; {:.1f} of its result prints exactly it.
#pragma once
#include <fmt/format.h>

#include <cmath>
#include <string>

namespace seqalloc {

inline double tenths(double v) {
    if (!std::isfinite(v)) return v;
    const double t = std::stod(fmt::format("{:.12g}", v * 10));
    return std::round(t) / 10 + 0.0;  // + 0.0: -0.0 prints as 0.0
}

}  // namespace seqalloc
