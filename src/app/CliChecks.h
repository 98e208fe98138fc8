#pragma once
/// @file CliChecks.h
/// Number checks for command-line options that CLI11's own do not make: NaN and infinities
/// pass CLI::PositiveNumber (every comparison with NaN is false), and a huge value overflows
/// what is computed from it.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>


namespace gisfluid::app {

inline std::string readable(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", v);
    return text;
}

/// A finite number in (0, @p max]; the message prints numbers readably (%g).
inline CLI::Validator finitePositive(double max) {
    return CLI::Validator(
        [max](std::string& text) -> std::string {
            char* end = nullptr;
            const double v = std::strtod(text.c_str(), &end);
            if (text.empty() || end != text.c_str() + text.size()) return "'" + text + "' is not a number";
            if (!std::isfinite(v)) return "'" + text + "' is not a finite number";
            if (!(v > 0.0)) return "must be > 0 (got " + text + ")";
            if (v > max) return "must be at most " + readable(max) + " (got " + readable(v) + ")";
            return std::string();
        },
        "FINITE > 0");
}

}  // namespace gisfluid::app
