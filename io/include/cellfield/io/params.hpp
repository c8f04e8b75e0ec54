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
  std::string key;  // dotted: "physics.Ca" is key Ca in table [physics]
  ParamType type = ParamType::Real;
  ParamValue def;
  double min = -std::numeric_limits<double>::infinity();  // inclusive, numeric types
  double max = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices;  // allowed strings (empty = any)
  std::string unit;                  // "1" for dimensionless
  std::string doc;
  // The key applies only when the string key `when_key` has one of
  // `when_values` (e.g. polar.Pa only with model.name = "polar"); a key set
  // where it does not apply is reported as unused (Params::unused).
  std::string when_key;
  std::vector<std::string> when_values;
  // A retired key: still accepted (with its old type and choices) so that old
  // configs and the parameter blocks of old files load, but it has no value in
  // the resolved set, and setting it is reported as unused, `doc` saying why.
  bool retired = false;
};

// A key that was set (in the file or with --set) but does nothing in this run.
struct UnusedKey {
  std::string key;
  std::string origin;  // the config file, or "--set KEY"
  std::string reason;  // e.g. "it applies only when model.name is \"polar\" (it is \"random\")"
};

class ParamRegistry {
 public:
  // Declaration helpers; each returns *this so that declarations chain.
  ParamRegistry& real(const std::string& key, double def, double min, double max, const std::string& unit,
                      const std::string& doc);
  ParamRegistry& integer(const std::string& key, long def, long min, long max, const std::string& unit,
                         const std::string& doc);
  ParamRegistry& flag(const std::string& key, bool def, const std::string& doc);
  ParamRegistry& text(const std::string& key, const std::string& def, std::vector<std::string> choices,
                      const std::string& doc);
  void add(ParamSpec spec);
  // The last declared key applies only when `key` (a string key) is one of `values`.
  ParamRegistry& when(const std::string& key, std::vector<std::string> values);
  // The same for an already declared key `of`.
  void applies_when(const std::string& of, const std::string& key, std::vector<std::string> values);
  // The last declared key is retired: accepted, ignored, reported as unused with `why`.
  ParamRegistry& retire(const std::string& why);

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
  Params(const ParamRegistry& reg, std::map<std::string, ParamValue> values, std::string source,
         std::vector<UnusedKey> unused = {});

  double real(const std::string& key) const;
  long integer(const std::string& key) const;
  bool flag(const std::string& key) const;
  const std::string& text(const std::string& key) const;
  bool has(const std::string& key) const { return values_.count(key) != 0; }
  // The keys set in the file or with --set that do nothing here: retired keys
  // and keys whose condition (ParamSpec::when_key) does not hold. In the
  // order they were set.
  const std::vector<UnusedKey>& unused() const { return unused_; }

  const std::map<std::string, ParamValue>& values() const { return values_; }
  const std::string& source() const { return source_; }
  // The resolved set as a TOML document (tables by key prefix, sorted). With
  // `only_applicable`, the keys whose condition (ParamSpec::when_key) does not
  // hold here are left out, so that the document loads again without a
  // warning (a run's config.toml).
  std::string to_toml(const ParamRegistry* only_applicable = nullptr) const;
  // Whether `key` does anything here: declared, not retired, and its
  // condition (ParamSpec::when_key), if any, holds.
  bool applies(const ParamRegistry& reg, const std::string& key) const;
  // An error about `key`, naming the config file it came from.
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  const ParamValue& get(const std::string& key) const;
  std::map<std::string, ParamValue> values_;
  std::string source_;
  std::vector<UnusedKey> unused_;
};

// Reports p.unused(): one warning line per key on stderr ("cellfield: warning:
// ORIGIN: key 'K' is not used: REASON"), or, when `strict`, a cellfield::Error
// (exit 2) naming every such key.
void report_unused(const Params& p, bool strict);
// The same for a list of keys (`source` names them when there are several).
void report_unused(const std::vector<UnusedKey>& unused, const std::string& source, bool strict);

// Reads `path` (may be empty: defaults only), applies `overrides` ("key=value",
// value in TOML syntax; bare words are taken as strings), validates every key
// against the registry. Throws cellfield::Error naming the file and key.
Params load_params(const ParamRegistry& reg, const std::string& path, const std::vector<std::string>& overrides = {});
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
