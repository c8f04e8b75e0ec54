#pragma once
// Range checks of numeric command-line options with plain messages:
// "--pixel-size: must be a positive number, got -1" (CLI11's PositiveNumber
// printed its bound, DBL_MAX, as a 310-digit number).
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <string>

namespace cellfield::apps::cli {

namespace detail {
inline CLI::Validator number_check(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& text) -> std::string {
        const char* what = allow_zero ? "a non-negative number" : "a positive number";
        char* end = nullptr;
        const double x = std::strtod(text.c_str(), &end);
        if (text.empty() || end == text.c_str() || *end != '\0')
          return std::string("must be ") + what + ", got '" + text + "'";
        if (!std::isfinite(x)) return std::string("must be a finite number, got ") + text;
        if (allow_zero ? x < 0 : !(x > 0)) return std::string("must be ") + what + ", got " + text;
        return {};
      },
      allow_zero ? "NONNEGATIVE" : "POSITIVE");
}
}  // namespace detail

inline const CLI::Validator positive = detail::number_check(false);
// A fraction strictly between 0 and 1.
inline const CLI::Validator open_fraction = CLI::Validator(
    [](std::string& text) -> std::string {
      char* end = nullptr;
      const double x = std::strtod(text.c_str(), &end);
      if (text.empty() || end == text.c_str() || *end != '\0' || !(x > 0 && x < 1))
        return "must be a number strictly between 0 and 1, got '" + text + "'";
      return {};
    },
    "FRACTION");
inline const CLI::Validator non_negative = detail::number_check(true);

}  // namespace cellfield::apps::cli
