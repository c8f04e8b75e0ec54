#include "cellfield/io/sweep.hpp"

#include <fmt/format.h>

#include <fstream>
#include <set>
#include <sstream>
#include <toml.hpp>

#include "cellfield/io/error.hpp"

namespace cellfield::io {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const SweepSpec& s, const std::string& what) {
  throw Error(fmt::format("{}: {}", s.file.string(), what));
}

ParamValue to_param(const toml::value& v, const SweepSpec& s, const std::string& where) {
  if (v.is_boolean()) return v.as_boolean();
  if (v.is_integer()) return long(v.as_integer());
  if (v.is_floating()) return double(v.as_floating());
  if (v.is_string()) return std::string(v.as_string());
  fail(s, fmt::format("{}: values must be numbers, booleans or strings", where));
}

std::vector<std::string> string_array(const toml::value& v, const SweepSpec& s, const std::string& key) {
  if (!v.is_array()) fail(s, fmt::format("'{}' must be an array of strings", key));
  std::vector<std::string> out;
  for (const auto& e : v.as_array()) {
    if (!e.is_string()) fail(s, fmt::format("'{}' must be an array of strings", key));
    out.push_back(e.as_string());
  }
  return out;
}

// The part of a run's folder name for one value: numbers as written (shortest
// form), strings with anything but [A-Za-z0-9.+-] replaced by '_'.
std::string name_part(const ParamValue& v) {
  std::string s = std::holds_alternative<std::string>(v) ? std::get<std::string>(v)
                  : std::holds_alternative<double>(v)    ? fmt::format("{}", std::get<double>(v))
                                                         : format_value(v);
  for (char& c : s)
    if (!(std::isalnum((unsigned char)c) || c == '.' || c == '-' || c == '+')) c = '_';
  return s;
}

}  // namespace

SweepSpec parse_sweep(const std::string& path) {
  SweepSpec s;
  s.file = path;
  if (!fs::exists(path)) throw Error(fmt::format("{}: cannot open sweep file", path));
  toml::value doc;
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(fmt::format("{}: cannot open sweep file", path));
    std::ostringstream text;
    text << in.rdbuf();
    // What toml11 cannot take safely; `args = []` is allowed here (so toml11's
    // crash on `x = []` followed by `x.y = ...` remains, docs/fuzzing.md).
    check_toml_text(text.str(), path, /*allow_empty_arrays=*/true);
    std::istringstream is(text.str());
    doc = toml::parse(is, path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(fmt::format("{}: malformed TOML: {}", path, e.what()));
  }
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  for (const auto& [key, v] : doc.as_table()) {
    if (key == "base") {
      if (!v.is_string()) fail(s, "'base' must be a string (a config file)");
      const fs::path b = std::string(v.as_string());
      s.base = b.is_absolute() ? b : dir / b;
      if (!fs::exists(s.base)) fail(s, fmt::format("base config '{}' not found", s.base.string()));
    } else if (key == "set") {
      s.set = string_array(v, s, "set");
    } else if (key == "launcher") {
      s.launcher = string_array(v, s, "launcher");
      if (s.launcher.empty() || s.launcher.front().empty())
        fail(s, "'launcher' must name a program, e.g. launcher = [\"mpirun\", \"-np\", \"4\"]");
    } else if (key == "threads" || key == "jobs") {
      if (!v.is_integer() || v.as_integer() < 1) fail(s, fmt::format("'{}' must be a positive integer", key));
      (key == "threads" ? s.threads : s.jobs) = int(v.as_integer());
    } else if (key == "axis") {
      if (!v.is_array()) fail(s, "'axis' must be an array of tables: [[axis]] key = ..., values = [...]");
      for (const auto& a : v.as_array()) {
        if (!a.is_table()) fail(s, "each [[axis]] must be a table with 'key' and 'values'");
        SweepAxis ax;
        for (const auto& [k, e] : a.as_table()) {
          if (k == "key" && e.is_string()) {
            ax.key = e.as_string();
          } else if (k == "values" && e.is_array()) {
            for (const auto& x : e.as_array()) ax.values.push_back(to_param(x, s, "[[axis]] values"));
          } else {
            fail(s, fmt::format("[[axis]]: unknown or mistyped key '{}' (expected key = \"section.name\", "
                                "values = [...])",
                                k));
          }
        }
        if (ax.key.empty()) fail(s, "an [[axis]] has no 'key'");
        if (ax.values.empty()) fail(s, fmt::format("[[axis]] '{}' has no values", ax.key));
        for (const SweepAxis& o : s.axes)
          if (o.key == ax.key) fail(s, fmt::format("[[axis]] '{}' appears twice", ax.key));
        s.axes.push_back(std::move(ax));
      }
    } else if (key == "analysis") {
      if (!v.is_table()) fail(s, "[analysis] must be a table");
      for (const auto& [k, e] : v.as_table()) {
        if (k != "args") fail(s, fmt::format("[analysis]: unknown key '{}' (expected args)", k));
        s.analysis_args = string_array(e, s, "analysis.args");
      }
    } else {
      fail(s, fmt::format("unknown key '{}' (expected base, set, threads, jobs, launcher, [[axis]], [analysis])", key));
    }
  }
  if (s.axes.empty()) fail(s, "no [[axis]]: nothing to sweep");
  return s;
}

std::vector<SweepRun> expand_sweep(const SweepSpec& s, const ParamRegistry& reg,
                                   const std::function<void(const Params&)>& validate) {
  // Short axis names (the part after the last dot) unless two axes share one.
  std::vector<std::string> label;
  std::set<std::string> seen, dup;
  for (const SweepAxis& a : s.axes) {
    const std::string l = a.key.substr(a.key.rfind('.') + 1);
    if (!seen.insert(l).second) dup.insert(l);
    label.push_back(l);
  }
  for (std::size_t i = 0; i < label.size(); ++i)
    if (dup.count(label[i])) label[i] = s.axes[i].key;

  std::vector<SweepRun> runs;
  std::vector<std::size_t> idx(s.axes.size(), 0);
  while (true) {
    SweepRun r;
    r.overrides = s.set;
    for (std::size_t i = 0; i < s.axes.size(); ++i) {
      const ParamValue& v = s.axes[i].values[idx[i]];
      r.values.push_back(v);
      r.overrides.push_back(s.axes[i].key + "=" + format_value(v));
      r.name += (i ? "_" : "") + label[i] + "=" + name_part(v);
    }
    // Every combination is validated before anything runs: a typo fails now.
    try {
      r.params = load_params(reg, s.base.string(), r.overrides);
      if (validate) validate(r.params);
    } catch (const Error& e) {
      throw Error(fmt::format("{}: run {}: {}", s.file.string(), r.name, e.what()), e.code());
    }
    runs.push_back(std::move(r));
    // Odometer over the axes, the last one fastest.
    std::size_t k = s.axes.size();
    while (k > 0 && ++idx[k - 1] == s.axes[k - 1].values.size()) idx[--k] = 0;
    if (k == 0) break;
  }
  return runs;
}

std::vector<UnusedKey> unused_in_every_run(const std::vector<SweepRun>& runs) {
  std::vector<UnusedKey> out;
  if (runs.empty()) return out;
  for (const UnusedKey& u : runs.front().params.unused()) {
    bool everywhere = true;
    for (std::size_t i = 1; i < runs.size() && everywhere; ++i) {
      bool here = false;
      for (const UnusedKey& v : runs[i].params.unused()) here = here || v.key == u.key;
      everywhere = here;
    }
    if (everywhere) out.push_back(u);
  }
  return out;
}

}  // namespace cellfield::io
