#include "cellfield/io/params.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <toml.hpp>

#include "cellfield/io/error.hpp"

namespace cellfield::io {

namespace {

const char* type_name(ParamType t) {
  switch (t) {
    case ParamType::Bool:
      return "bool";
    case ParamType::Int:
      return "integer";
    case ParamType::Real:
      return "real";
    case ParamType::String:
      return "string";
  }
  return "?";
}

// Flattens nested TOML tables into dotted keys.
void flatten(const toml::value& v, const std::string& prefix, std::vector<std::pair<std::string, toml::value>>& out) {
  if (v.is_table()) {
    for (const auto& [k, sub] : v.as_table()) {
      flatten(sub, prefix.empty() ? k : prefix + "." + k, out);
    }
  } else {
    out.emplace_back(prefix, v);
  }
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

// Edit distance with adjacent transpositions (optimal string alignment): the
// number of typed characters wrong, missing, extra or swapped.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}

std::string edit_hint(const ParamRegistry& reg, const std::string& key) {
  // The declared key closest to the typed one (case ignored; ties go to the
  // longer common prefix, so 'physics.vo' gives 'physics.v0'): one edit away,
  // else a key with the same name in another table ('numerics.Ca' gives
  // 'physics.Ca'), else the closest within two edits or a quarter of its length.
  const std::string k = lower(key);
  const auto dot = k.rfind('.');
  const std::string last = dot == std::string::npos ? k : k.substr(dot + 1);
  auto prefix = [&](const std::string& s) {
    std::size_t i = 0;
    while (i < s.size() && i < k.size() && s[i] == k[i]) ++i;
    return i;
  };
  const ParamSpec* best = nullptr;
  std::size_t best_d = std::string::npos, best_p = 0;
  for (const auto& s : reg.specs()) {
    const std::string l = lower(s.key);
    const std::size_t d = edit_distance(k, l), p = prefix(l);
    if (d < best_d || (d == best_d && p > best_p)) best_d = d, best_p = p, best = &s;
  }
  const auto hint = [](const std::string& name) { return fmt::format(" (did you mean '{}'?)", name); };
  if (best && best_d <= 1) return hint(best->key);
  for (const auto& s : reg.specs()) {
    const auto d = s.key.rfind('.');
    if (lower(d == std::string::npos ? s.key : s.key.substr(d + 1)) == last) return hint(s.key);
  }
  if (best && best_d <= std::max<std::size_t>(2, best->key.size() / 4)) return hint(best->key);
  return " (see `cellfield run --help-params`)";
}

ParamValue convert(const ParamSpec& spec, const toml::value& v, const std::string& where) {
  auto wrong = [&](const char* got) -> Error {
    return Error(
        fmt::format("{}: key '{}' must be a {} ({}), got {}", where, spec.key, type_name(spec.type), spec.doc, got));
  };
  const char* got = v.is_boolean()    ? "a bool"
                    : v.is_integer()  ? "an integer"
                    : v.is_floating() ? "a real"
                    : v.is_string()   ? "a string"
                    : v.is_array()    ? "an array"
                                      : "another type";
  switch (spec.type) {
    case ParamType::Bool:
      if (!v.is_boolean()) throw wrong(got);
      return v.as_boolean();
    case ParamType::Int:
      if (!v.is_integer()) throw wrong(got);
      return long(v.as_integer());
    case ParamType::Real:
      if (v.is_integer()) return double(v.as_integer());
      if (!v.is_floating()) throw wrong(got);
      return double(v.as_floating());
    case ParamType::String:
      if (!v.is_string()) throw wrong(got);
      return std::string(v.as_string().str);
  }
  throw wrong(got);
}

void check_range(const ParamSpec& spec, const ParamValue& val, const std::string& where) {
  if (spec.type == ParamType::Int || spec.type == ParamType::Real) {
    const double x = spec.type == ParamType::Int ? double(std::get<long>(val)) : std::get<double>(val);
    if (!std::isfinite(x)) throw Error(fmt::format("{}: key '{}' is not a finite number", where, spec.key));
    if (x < spec.min || x > spec.max) {
      throw Error(fmt::format("{}: key '{}' = {} is out of range [{}, {}] ({}{})", where, spec.key, format_value(val),
                              spec.min, spec.max, spec.doc, spec.unit.empty() ? "" : ", unit " + spec.unit));
    }
  }
  if (spec.type == ParamType::String && !spec.choices.empty()) {
    const auto& s = std::get<std::string>(val);
    if (std::find(spec.choices.begin(), spec.choices.end(), s) == spec.choices.end()) {
      std::string list;
      for (const auto& c : spec.choices) list += (list.empty() ? "" : ", ") + c;
      throw Error(fmt::format("{}: key '{}' = \"{}\" is not one of: {}", where, spec.key, s, list));
    }
  }
}

// Offset of the first byte that is not part of valid UTF-8, or npos. TOML
// documents must be UTF-8; checking here also keeps invalid bytes away from
// toml11 3.7, whose error path for them reads out of bounds (found by fuzzing).
std::size_t first_invalid_utf8(const std::string& s) {
  std::size_t i = 0;
  const std::size_t n = s.size();
  while (i < n) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    std::size_t len = 0;
    unsigned cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      len = 2, cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      len = 3, cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      len = 4, cp = c & 0x07;
    } else {
      return i;
    }
    if (i + len > n) return i;
    for (std::size_t k = 1; k < len; ++k) {
      const unsigned char d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return i;
      cp = (cp << 6) | (d & 0x3F);
    }
    const unsigned min_cp[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < min_cp[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return i;
    i += len;
  }
  return std::string::npos;
}

// Arrays and inline tables may nest at most this deep in a config (real ones
// nest 1 or 2 levels). toml11 parses them recursively: about 10000 levels
// overflowed the stack of `cellfield run` (found by fuzz_params).
constexpr int kMaxTomlNesting = 64;

// What toml11 3.7 cannot take safely, found by a scan that skips strings and
// comments: the offset of the first '[' or '{' nested deeper than
// kMaxTomlNesting, and of the first empty array `[]` (toml11 calls back() on
// it when a later dotted key or table header goes through its key, e.g.
// `a = []` then `a.b = 1`: a crash; found by fuzz_params). No cellfield
// setting takes an array, so an empty one is never needed.
struct TomlHazards {
  std::size_t too_deep = std::string::npos;
  std::size_t empty_array = std::string::npos;
};

TomlHazards scan_toml_hazards(const std::string& s) {
  const std::size_t n = s.size();
  TomlHazards h;
  int depth = 0;
  // Skips a multi-line string opened at i (three `q`s) to just after its
  // closing run of 3-5 `q`s (1-2 quotes before the closing ones are content).
  auto skip_multiline = [&](std::size_t i, char q, bool escapes) {
    for (i += 3; i < n; ++i) {
      if (escapes && s[i] == '\\') {
        ++i;
      } else if (s[i] == q && i + 2 < n && s[i + 1] == q && s[i + 2] == q) {
        std::size_t end = i + 3;
        while (end < n && end < i + 5 && s[end] == q) ++end;
        return end;
      }
    }
    return n;
  };
  // Offset of the first character after i that is not blank, a newline or in
  // a comment.
  auto next_token = [&](std::size_t i) {
    while (i < n) {
      if (s[i] == '#') {
        while (i < n && s[i] != '\n') ++i;
      } else if (s[i] == ' ' || s[i] == '\t' || s[i] == '\r' || s[i] == '\n') {
        ++i;
      } else {
        break;
      }
    }
    return i;
  };
  for (std::size_t i = 0; i < n;) {
    const char c = s[i];
    if (c == '#') {
      while (i < n && s[i] != '\n') ++i;
    } else if (c == '"' || c == '\'') {
      if (i + 2 < n && s[i + 1] == c && s[i + 2] == c) {
        i = skip_multiline(i, c, c == '"');
        continue;
      }
      for (++i; i < n && s[i] != c && s[i] != '\n'; ++i)
        if (c == '"' && s[i] == '\\') ++i;
      ++i;
      continue;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxTomlNesting && h.too_deep == std::string::npos) h.too_deep = i;
      if (c == '[' && h.empty_array == std::string::npos) {
        const std::size_t j = next_token(i + 1);
        if (j < n && s[j] == ']') h.empty_array = i;
      }
      if (h.too_deep != std::string::npos) break;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
    ++i;
  }
  return h;
}

// toml11 explains a syntax error over several lines (message, file, the line
// with a caret, hints); cellfield errors are one line: "line N: message
// (explanation): source text".
std::string one_line_toml_error(const std::string& what) {
  std::vector<std::string> lines;
  std::istringstream is(what);
  for (std::string l; std::getline(is, l);) lines.push_back(l);
  if (lines.empty()) return what;
  std::string msg = lines[0];
  if (msg.rfind("[error] ", 0) == 0) msg = msg.substr(8);
  std::string lineno, text, note;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto bar = lines[i].find(" | ");
    if (bar == std::string::npos) continue;
    const std::string left = lines[i].substr(0, bar), right = lines[i].substr(bar + 3);
    if (left.find_first_not_of(' ') != std::string::npos && lineno.empty()) {
      lineno = left.substr(left.find_first_not_of(' '));
      text = right;
    } else if (!lineno.empty() && note.empty()) {
      const auto dash = right.find("--- ");
      if (dash != std::string::npos) note = right.substr(dash + 4);
    }
  }
  std::string out = lineno.empty() ? msg : "line " + lineno + ": " + msg;
  if (!note.empty()) out += " (" + note + ")";
  if (!text.empty()) out += ": " + text;
  return out;
}

toml::value parse_override_value(const std::string& text) {
  const TomlHazards h = scan_toml_hazards(text);
  if (first_invalid_utf8(text) != std::string::npos || h.too_deep != std::string::npos ||
      h.empty_array != std::string::npos)
    return toml::value(text);  // refused as a value later
  try {
    std::istringstream is("v = " + text);
    const auto doc = toml::parse(is, "--set");
    return toml::find(doc, "v");
  } catch (const std::exception&) {
    // TOML spells them nan and inf only; NaN, Inf, -INF, infinity on a
    // command line mean the same and are refused as non-finite numbers.
    std::string t = lower(text);
    const bool minus = !t.empty() && t[0] == '-';
    if (!t.empty() && (t[0] == '+' || t[0] == '-')) t.erase(0, 1);
    if (t == "nan") return toml::value(std::numeric_limits<double>::quiet_NaN());
    if (t == "inf" || t == "infinity")
      return toml::value(minus ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity());
    return toml::value(text);  // a bare word: a string
  }
}

}  // namespace

std::string format_value(const ParamValue& v) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, bool>) {
          return x ? "true" : "false";
        } else if constexpr (std::is_same_v<T, long>) {
          return std::to_string(x);
        } else if constexpr (std::is_same_v<T, double>) {
          std::string s = fmt::format("{}", x);  // shortest round-trip form
          if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
          return s;
        } else {
          std::string out = "\"";
          for (char c : x) {
            if (c == '"' || c == '\\') out += '\\';
            out += c;
          }
          return out + "\"";
        }
      },
      v);
}

ParamRegistry& ParamRegistry::real(const std::string& key, double def, double min, double max, const std::string& unit,
                                   const std::string& doc) {
  add({key, ParamType::Real, def, min, max, {}, unit, doc});
  return *this;
}
ParamRegistry& ParamRegistry::integer(const std::string& key, long def, long min, long max, const std::string& unit,
                                      const std::string& doc) {
  add({key, ParamType::Int, def, double(min), double(max), {}, unit, doc});
  return *this;
}
ParamRegistry& ParamRegistry::flag(const std::string& key, bool def, const std::string& doc) {
  add({key, ParamType::Bool, def, 0, 1, {}, "", doc});
  return *this;
}
ParamRegistry& ParamRegistry::text(const std::string& key, const std::string& def, std::vector<std::string> choices,
                                   const std::string& doc) {
  add({key, ParamType::String, def, 0, 0, std::move(choices), "", doc});
  return *this;
}

ParamRegistry& ParamRegistry::when(const std::string& key, std::vector<std::string> values) {
  if (specs_.empty()) throw Error("internal: when() before any declaration", ExitCode::internal);
  applies_when(specs_.back().key, key, std::move(values));
  return *this;
}

void ParamRegistry::applies_when(const std::string& of, const std::string& key, std::vector<std::string> values) {
  const ParamSpec* cond = find(key);
  if (!cond || cond->type != ParamType::String)
    throw Error("internal: condition of '" + of + "' on '" + key + "', not a declared string key", ExitCode::internal);
  for (auto& s : specs_)
    if (s.key == of) {
      s.when_key = key;
      s.when_values = std::move(values);
      return;
    }
  throw Error("internal: parameter '" + of + "' was never declared", ExitCode::internal);
}

ParamRegistry& ParamRegistry::retire(const std::string& why) {
  if (specs_.empty()) throw Error("internal: retire() before any declaration", ExitCode::internal);
  specs_.back().retired = true;
  specs_.back().doc = why;
  return *this;
}

void ParamRegistry::add(ParamSpec spec) {
  if (find(spec.key)) throw Error("internal: parameter '" + spec.key + "' declared twice", ExitCode::internal);
  specs_.push_back(std::move(spec));
}

const ParamSpec* ParamRegistry::find(const std::string& key) const {
  for (const auto& s : specs_)
    if (s.key == key) return &s;
  return nullptr;
}

std::string ParamRegistry::help() const {
  std::vector<const ParamSpec*> sorted;
  for (const auto& s : specs_) sorted.push_back(&s);
  std::sort(sorted.begin(), sorted.end(), [](auto* a, auto* b) { return a->key < b->key; });
  std::string out;
  for (const auto* s : sorted) {
    std::string range;
    if (s->type == ParamType::Int || s->type == ParamType::Real) {
      range = fmt::format("[{}, {}]", s->min, s->max);
    } else if (!s->choices.empty()) {
      for (const auto& c : s->choices) range += (range.empty() ? "{" : "|") + c;
      range += "}";
    }
    std::string doc = s->retired ? "retired, ignored: " + s->doc : s->doc;
    if (!s->when_key.empty()) {
      std::string vals;
      for (const auto& v : s->when_values) vals += (vals.empty() ? "" : "|") + v;
      doc += fmt::format(" (only with {} = {})", s->when_key, vals);
    }
    out += fmt::format("{:<28} {:<8} default {:<12} {:<22} {:<10} {}\n", s->key, type_name(s->type),
                       format_value(s->def), range, s->unit.empty() ? "" : "[" + s->unit + "]", doc);
  }
  return out;
}

Params::Params(const ParamRegistry& reg, std::map<std::string, ParamValue> values, std::string source,
               std::vector<UnusedKey> unused)
    : values_(std::move(values)), source_(std::move(source)), unused_(std::move(unused)) {}

void report_unused(const std::vector<UnusedKey>& unused, const std::string& source, bool strict) {
  if (unused.empty()) return;
  if (strict) {
    std::string list;
    for (const auto& u : unused) list += fmt::format("{}'{}' ({})", list.empty() ? "" : "; ", u.key, u.reason);
    if (unused.size() == 1) throw Error(fmt::format("{}: key {} is not used (--strict)", unused.front().origin, list));
    throw Error(fmt::format("{}: {} keys are not used (--strict): {}", source, unused.size(), list));
  }
  for (const auto& u : unused)
    fmt::print(stderr, "cellfield: warning: {}: key '{}' is not used: {}\n", u.origin, u.key, u.reason);
}

void report_unused(const Params& p, bool strict) { report_unused(p.unused(), p.source(), strict); }

const ParamValue& Params::get(const std::string& key) const {
  auto it = values_.find(key);
  if (it == values_.end()) throw Error("internal: parameter '" + key + "' was never declared", ExitCode::internal);
  return it->second;
}
double Params::real(const std::string& key) const { return std::get<double>(get(key)); }
long Params::integer(const std::string& key) const { return std::get<long>(get(key)); }
bool Params::flag(const std::string& key) const { return std::get<bool>(get(key)); }
const std::string& Params::text(const std::string& key) const { return std::get<std::string>(get(key)); }

void Params::fail(const std::string& key, const std::string& what) const {
  throw Error(fmt::format("{}: key '{}': {}", source_.empty() ? "parameters" : source_, key, what));
}

namespace {
// Whether the condition of `spec` (ParamSpec::when_key) holds in the resolved
// `values` (which hold every declared key; the condition's key is a string key,
// ParamRegistry::applies_when).
bool condition_holds(const ParamSpec& spec, const std::map<std::string, ParamValue>& values) {
  if (spec.when_key.empty()) return true;
  const std::string& now = std::get<std::string>(values.at(spec.when_key));
  return std::find(spec.when_values.begin(), spec.when_values.end(), now) != spec.when_values.end();
}
}  // namespace

bool Params::applies(const ParamRegistry& reg, const std::string& key) const {
  const ParamSpec* spec = reg.find(key);
  return spec && !spec->retired && condition_holds(*spec, values_);
}

std::string Params::to_toml(const ParamRegistry* only_applicable) const {
  // Group by table (everything before the last dot).
  std::map<std::string, std::vector<std::pair<std::string, const ParamValue*>>> tables;
  for (const auto& [k, v] : values_) {
    if (only_applicable && !applies(*only_applicable, k)) continue;
    const auto dot = k.rfind('.');
    tables[dot == std::string::npos ? "" : k.substr(0, dot)].emplace_back(
        dot == std::string::npos ? k : k.substr(dot + 1), &v);
  }
  std::string out = "# cellfield resolved parameters\n";
  for (const auto& [table, entries] : tables) {
    if (!table.empty()) out += "\n[" + table + "]\n";
    for (const auto& [k, v] : entries) out += k + " = " + format_value(*v) + "\n";
  }
  return out;
}

namespace {
// Parses checked TOML text; errors name `source`.
toml::value parse_document(const std::string& toml_text, const std::string& source) {
  check_toml_text(toml_text, source);
  try {
    std::istringstream is(toml_text);
    return toml::parse(is, source);
  } catch (const toml::syntax_error& e) {
    throw Error(fmt::format("{}: malformed TOML: {}", source, one_line_toml_error(e.what())));
  } catch (const std::exception& e) {
    throw Error(fmt::format("{}: cannot parse TOML: {}", source, e.what()));
  }
}
}  // namespace

std::map<std::string, double> numeric_entries(const std::string& toml_text, const std::string& source) {
  std::map<std::string, double> out;
  if (toml_text.empty()) return out;
  std::vector<std::pair<std::string, toml::value>> entries;
  flatten(parse_document(toml_text, source), "", entries);
  for (const auto& [key, v] : entries) {
    if (v.is_floating())
      out[key] = v.as_floating();
    else if (v.is_integer())
      out[key] = double(v.as_integer());
    else if (v.is_boolean())
      out[key] = v.as_boolean() ? 1.0 : 0.0;
  }
  return out;
}

Params parse_params(const ParamRegistry& reg, const std::string& toml_text, const std::string& source,
                    const std::vector<std::string>& overrides) {
  std::map<std::string, ParamValue> values;
  for (const auto& s : reg.specs())
    if (!s.retired) values[s.key] = s.def;

  std::vector<std::pair<std::string, toml::value>> entries;
  if (!toml_text.empty()) flatten(parse_document(toml_text, source), "", entries);
  std::vector<std::pair<std::string, std::string>> where;  // key -> origin for messages
  for (auto& e : entries) where.emplace_back(e.first, source);
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos || eq == 0) throw Error(fmt::format("--set '{}': expected key=value", o));
    std::string key = o.substr(0, eq);
    key.erase(key.find_last_not_of(" \t") + 1);
    std::string val = o.substr(eq + 1);
    val.erase(0, val.find_first_not_of(" \t"));
    entries.emplace_back(key, parse_override_value(val));
    where.emplace_back(key, "--set " + key);
  }
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& [key, v] = entries[i];
    const auto& origin = where[i].second;
    const ParamSpec* spec = reg.find(key);
    if (!spec) throw Error(fmt::format("{}: unknown key '{}'{}", origin, key, edit_hint(reg, key)));
    ParamValue val = convert(*spec, v, origin);
    check_range(*spec, val, origin);
    if (!spec->retired) values[key] = std::move(val);
  }
  // Keys set that do nothing here, each once (the last place that set it).
  std::vector<UnusedKey> unused;
  for (std::size_t i = entries.size(); i-- > 0;) {
    const std::string& key = entries[i].first;
    bool later = false;
    for (const auto& u : unused) later = later || u.key == key;
    if (later) continue;
    const ParamSpec* spec = reg.find(key);
    if (spec->retired) {
      unused.push_back({key, where[i].second, spec->doc});
    } else if (!condition_holds(*spec, values)) {
      const std::string& now = std::get<std::string>(values.at(spec->when_key));
      std::string vals;
      for (std::size_t k = 0; k < spec->when_values.size(); ++k)
        vals += (k == 0 ? "" : k + 1 == spec->when_values.size() ? " or " : ", ") + format_value(spec->when_values[k]);
      unused.push_back(
          {key, where[i].second,
           fmt::format("it applies only when {} is {} (it is {})", spec->when_key, vals, format_value(now))});
    }
  }
  // The file's keys by name (a TOML table has no order), then the --set ones as given.
  std::reverse(unused.begin(), unused.end());
  const auto from_set = [](const UnusedKey& u) { return u.origin.rfind("--set ", 0) == 0; };
  std::stable_sort(unused.begin(), unused.end(), [&](const UnusedKey& a, const UnusedKey& b) {
    if (from_set(a) != from_set(b)) return !from_set(a);
    return !from_set(a) && a.key < b.key;
  });
  return Params(reg, std::move(values), source, std::move(unused));
}

void check_toml_text(const std::string& text, const std::string& source, bool allow_empty_arrays) {
  if (const auto bad = first_invalid_utf8(text); bad != std::string::npos) {
    const auto line = 1 + std::count(text.begin(), text.begin() + long(bad), '\n');
    throw Error(fmt::format("{}: malformed TOML: line {}: byte 0x{:02x} is not valid UTF-8", source, line,
                            static_cast<unsigned char>(text[bad])));
  }
  const TomlHazards h = scan_toml_hazards(text);
  auto line_of = [&](std::size_t pos) { return 1 + std::count(text.begin(), text.begin() + long(pos), '\n'); };
  if (h.too_deep != std::string::npos)
    throw Error(fmt::format("{}: malformed TOML: line {}: arrays or inline tables nested deeper than {} levels", source,
                            line_of(h.too_deep), kMaxTomlNesting));
  if (h.empty_array != std::string::npos && !allow_empty_arrays)
    throw Error(fmt::format("{}: malformed TOML: line {}: empty array (no cellfield setting takes one)", source,
                            line_of(h.empty_array)));
}

Params load_params(const ParamRegistry& reg, const std::string& path, const std::vector<std::string>& overrides) {
  std::string text;
  std::string source = path.empty() ? "defaults" : path;
  if (!path.empty()) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
      throw Error(fmt::format("{}: cannot open config file (it is a folder)", path));
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(fmt::format("{}: cannot open config file", path));
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw Error(fmt::format("{}: cannot read config file", path));
    text = ss.str();
    if (text.empty()) text = "\n";
  }
  return parse_params(reg, text, source, overrides);
}

}  // namespace cellfield::io
