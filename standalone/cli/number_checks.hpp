#pragma once
// Checks of numeric options, with messages that say what was expected: CLI11's own
// range checks print the range's ends in full ("0 to 1797693…") and let NaN through.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <string>

namespace pyre::cli {

template <typename Accept>
CLI::Validator number_check(const std::string& description, const std::string& expected, Accept accept) {
    return CLI::Validator(
        [expected, accept](std::string& text) -> std::string {
            std::size_t used = 0;
            double v = 0.0;
            try {
                v = std::stod(text, &used);
            } catch (const std::exception&) {
                return {};  // not a number at all: CLI11's conversion reports it
            }
            return accept(v) ? std::string() : "'" + text + "': expected " + expected;
        },
        description, expected);
}

// Every floating-point option gets this first (main.cpp): no parameter means anything
// at NaN or ±Inf.
inline const CLI::Validator FiniteNumber =
    number_check("", "a finite number", [](double v) { return std::isfinite(v); });
inline const CLI::Validator NonNegativeNumber =
    number_check("NONNEGATIVE", "a number >= 0", [](double v) { return v >= 0.0; });
inline const CLI::Validator PositiveNumber =
    number_check("POSITIVE", "a number > 0", [](double v) { return v > 0.0; });

// A number in [lo, hi], or (lo, hi) when open: checked whether or not the option is used
// by the rest of the command line (a wall albedo of 2 is an error without --walls too).
inline CLI::Validator number_in(double lo, double hi, bool open = false) {
    char range[64];
    std::snprintf(range, sizeof range, open ? "(%g, %g)" : "[%g, %g]", lo, hi);
    return number_check(range, std::string("a number in ") + range, [lo, hi, open](double v) {
        return open ? (v > lo && v < hi) : (v >= lo && v <= hi);
    });
}

}  // namespace pyre::cli
