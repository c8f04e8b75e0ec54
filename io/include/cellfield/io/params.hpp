#pragma once
// Parameters: each one declared once (name, type, default, range, unit, doc).
// From that single declaration come validation of TOML files and `--set`
// overrides, the `--help-params` listing, and the resolved parameter block that
// is stored in every output file.
#include <limits>
#include <map>
#include <string>
#include <variant>
#include <vector>

namespace cellfield::io {

enum class ParamType { Bool, Int, Real, String };

using ParamValue = std::variant<bool, long, double, std::string>;

struct ParamSpec {
  std::string key;   // dotted: "physics.Ca" is key Ca in table [physics]
  ParamType type = ParamType::Real;
  ParamValue def;
  double min = -std::numeric_limits<double>::infinity();  // inclusive, numeric types
  double max = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices;                       // allowed strings (empty = any)
  std::string unit;                                       // "1" for dimensionless
  std::string doc;
};

class ParamRegistry {
 public:
  // Declaration helpers; each returns *this so that declarations chain.
  ParamRegistry& real(const std::string& key, double def, double min, double max,
                      const std::string& unit, const std::string& doc);
  ParamRegistry& integer(const std::string& key, long def, long min, long max,
                         const std::string& unit, const std::string& doc);
  ParamRegistry& flag(const std::string& key, bool def, const std::string& doc);
  ParamRegistry& text(const std::string& key, const std::string& def,
                      std::vector<std::string> choices, const std::string& doc);
  void add(ParamSpec spec);

  const ParamSpec* find(const std::string& key) const;
  const std::vector<ParamSpec>& specs() const { return specs_; }
  // Human-readable table of every parameter (for --help-params).
  std::string help() const;

 private:
  std::vector<ParamSpec> specs_;
};

// A fully resolved parameter set: every declared key has a validated value.
class Params {
 public:
  Params() = default;
  Params(const ParamRegistry& reg, std::map<std::string, ParamValue> values, std::string source);

  double real(const std::string& key) const;
  long integer(const std::string& key) const;
  bool flag(const std::string& key) const;
  const std::string& text(const std::string& key) const;
  bool has(const std::string& key) const { return values_.count(key) != 0; }

  const std::map<std::string, ParamValue>& values() const { return values_; }
  const std::string& source() const { return source_; }
  // The resolved set as a TOML document (tables by key prefix, sorted).
  std::string to_toml() const;
  // An error about `key`, naming the config file it came from.
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  const ParamValue& get(const std::string& key) const;
  std::map<std::string, ParamValue> values_;
  std::string source_;
};

// Reads `path` (may be empty: defaults only), applies `overrides` ("key=value",
// value in TOML syntax; bare words are taken as strings), validates every key
// against the registry. Throws cellfield::Error naming the file and key.
Params load_params(const ParamRegistry& reg, const std::string& path,
                   const std::vector<std::string>& overrides = {});
// The same from TOML text (`source` names it in messages).
Params parse_params(const ParamRegistry& reg, const std::string& toml_text, const std::string& source,
                    const std::vector<std::string>& overrides = {});

std::string format_value(const ParamValue& v);

// The numeric entries (reals, integers; booleans as 0/1) of a TOML document as
// dotted keys ("physics.eps"), without a registry: for readers of the resolved
// parameter block stored in output files. Throws cellfield::Error naming
// `source` when the text is not valid TOML.
std::map<std::string, double> numeric_entries(const std::string& toml_text, const std::string& source);

// Throws cellfield::Error (exit 2, "SOURCE: malformed TOML: line N: ...") when
// `text` is not UTF-8, nests arrays / inline tables deeper than 64 levels or
// (unless allowed) holds an empty array: on each of these toml11 3.7 can read
// out of bounds or crash (found by fuzzing; an empty array only when a later
// dotted key or table header goes through its key). parse_params calls it
// without empty arrays (no setting takes an array); so must any other reader
// of TOML text.
void check_toml_text(const std::string& text, const std::string& source, bool allow_empty_arrays = false);

}  // namespace cellfield::io
