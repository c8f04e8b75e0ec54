#pragma once
// The reference layer of the tests (docs/testing.md): small JSON files in
// tests/reference/data/, one per case, holding the numbers a short run or an
// analysis of a fixed input gave when the file was last regenerated, and the
// relative tolerance they are compared with.
//
//   check_reference("models/polar", values, 1e-8, "what was run");
//
// compares every value with the file's (|got - ref| <= rel_tol |ref|; strings,
// integers stored as such and NaN / null exactly) and fails on a key missing on
// either side. With CELLFIELD_REGENERATE_REFERENCES=1 in the environment it
// rewrites the file instead (`cmake --build build --target
// regenerate-references` runs every reference test that way).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>

namespace cellfield::test {

// Reals are compared with the tolerance; integers (counts) and strings exactly.
using RefValue = std::variant<double, long long, std::string>;
using RefValues = std::map<std::string, RefValue>;

inline bool regenerating_references() {
  const char* e = std::getenv("CELLFIELD_REGENERATE_REFERENCES");
  return e && std::string(e) == "1";
}

inline std::filesystem::path reference_path(const std::string& name) {
  return std::filesystem::path(CELLFIELD_SOURCE_DIR) / "tests" / "reference" / "data" / (name + ".json");
}

// The numbers and strings of a JSON document (a summary.json), flattened to
// dotted keys ("P_q.6", "k_gamma_ci.0"); booleans as 0 / 1, null as NaN.
inline void flatten_json(const nlohmann::json& j, const std::string& prefix, RefValues& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) flatten_json(v, prefix.empty() ? k : prefix + "." + k, out);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) flatten_json(j[i], prefix + "." + std::to_string(i), out);
  } else if (j.is_number_integer()) {
    out[prefix] = j.get<long long>();
  } else if (j.is_number()) {
    out[prefix] = j.get<double>();
  } else if (j.is_boolean()) {
    out[prefix] = j.get<bool>() ? 1.0 : 0.0;
  } else if (j.is_null()) {
    out[prefix] = std::nan("");
  } else if (j.is_string()) {
    out[prefix] = j.get<std::string>();
  }
}

inline void check_reference(const std::string& name, const RefValues& values, double rel_tol,
                            const std::string& description) {
  const auto path = reference_path(name);
  if (regenerating_references()) {
    nlohmann::json j;
    j["description"] = description;
    j["rel_tol"] = rel_tol;
    j["values"] = nlohmann::json::object();
    for (const auto& [k, v] : values) {
      if (const auto* s = std::get_if<std::string>(&v)) {
        j["values"][k] = *s;
      } else if (const auto* n = std::get_if<long long>(&v)) {
        j["values"][k] = *n;
      } else {
        const double x = std::get<double>(v);
        if (std::isfinite(x))
          j["values"][k] = x;
        else
          j["values"][k] = nullptr;
      }
    }
    std::filesystem::create_directories(path.parent_path());
    std::ofstream(path) << j.dump(2) << "\n";
    std::printf("regenerated %s (%zu values)\n", path.c_str(), values.size());
    return;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in.good()) << path << " is missing: regenerate the references (docs/testing.md)";
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.value("rel_tol", -1.0), rel_tol) << path << ": the tolerance in the file is not the test's";
  const auto& ref = j.at("values");
  for (const auto& [k, v] : ref.items())
    EXPECT_TRUE(values.count(k)) << name << ": reference key '" << k << "' is no longer produced";
  for (const auto& [k, v] : values) {
    if (!ref.contains(k)) {
      ADD_FAILURE() << name << ": key '" << k << "' has no reference value";
      continue;
    }
    const auto& r = ref[k];
    if (const auto* s = std::get_if<std::string>(&v)) {
      EXPECT_TRUE(r.is_string() && r.get<std::string>() == *s)
          << name << ": " << k << " = \"" << *s << "\", reference " << r.dump();
      continue;
    }
    if (const auto* n = std::get_if<long long>(&v)) {
      EXPECT_TRUE(r.is_number_integer() && r.get<long long>() == *n)
          << name << ": " << k << " = " << *n << ", reference " << r.dump();
      continue;
    }
    const double x = std::get<double>(v);
    if (r.is_null()) {
      EXPECT_FALSE(std::isfinite(x)) << name << ": " << k << " = " << x << ", reference null (NaN)";
    } else if (r.is_number()) {
      const double want = r.get<double>();
      EXPECT_LE(std::abs(x - want), rel_tol * std::abs(want))
          << name << ": " << k << " = " << x << ", reference " << want << " (relative difference "
          << std::abs(x - want) / std::abs(want) << ", tolerance " << rel_tol << ")";
    } else {
      ADD_FAILURE() << name << ": reference of " << k << " is " << r.dump() << ", got a number";
    }
  }
}

}  // namespace cellfield::test
