#include <gtest/gtest.h>

#include "cellfield/io/error.hpp"
#include "cellfield/io/params.hpp"

using namespace cellfield;

namespace {
io::ParamRegistry registry() {
  io::ParamRegistry r;
  r.real("physics.Ca", 0.018, 1e-8, 1e8, "1", "capillary number")
      .integer("numerics.patch_size", 128, 8, 4096, "points", "patch side")
      .flag("output.flag", false, "a flag")
      .text("model.name", "random", {"random", "polar"}, "model");
  return r;
}

std::string message_of(const std::string& toml, std::vector<std::string> set = {}) {
  try {
    io::parse_params(registry(), toml, "cfg.toml", set);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::usage);
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Params, DefaultsAndOverrides) {
  const auto p = io::parse_params(registry(), "[physics]\nCa = 0.5\n", "cfg.toml", {"numerics.patch_size=64"});
  EXPECT_DOUBLE_EQ(p.real("physics.Ca"), 0.5);
  EXPECT_EQ(p.integer("numerics.patch_size"), 64);
  EXPECT_EQ(p.text("model.name"), "random");
  EXPECT_FALSE(p.flag("output.flag"));
}

TEST(Params, IntegerAcceptedForReal) {
  const auto p = io::parse_params(registry(), "physics.Ca = 2\n", "cfg.toml");
  EXPECT_DOUBLE_EQ(p.real("physics.Ca"), 2.0);
}

TEST(Params, UnknownKeyNamesKeyAndFile) {
  const auto m = message_of("[physics]\nCaa = 0.5\n");
  EXPECT_NE(m.find("cfg.toml"), std::string::npos) << m;
  EXPECT_NE(m.find("physics.Caa"), std::string::npos) << m;
}

TEST(Params, WrongTypeNamesKey) {
  const auto m = message_of("[numerics]\npatch_size = \"big\"\n");
  EXPECT_NE(m.find("numerics.patch_size"), std::string::npos) << m;
  EXPECT_NE(m.find("integer"), std::string::npos) << m;
}

TEST(Params, OutOfRangeNamesKeyAndRange) {
  const auto m = message_of("[physics]\nCa = -1.0\n");
  EXPECT_NE(m.find("physics.Ca"), std::string::npos) << m;
  EXPECT_NE(m.find("out of range"), std::string::npos) << m;
}

TEST(Params, NanRefused) {
  const auto m = message_of("[physics]\nCa = nan\n");
  EXPECT_NE(m.find("physics.Ca"), std::string::npos) << m;
}

TEST(Params, BadChoiceListsChoices) {
  const auto m = message_of("model.name = \"nematicc\"\n");
  EXPECT_NE(m.find("random, polar"), std::string::npos) << m;
}

TEST(Params, MalformedTomlNamesFile) {
  const auto m = message_of("[physics\nCa = 1\n");
  EXPECT_NE(m.find("cfg.toml"), std::string::npos) << m;
  EXPECT_NE(m.find("malformed"), std::string::npos) << m;
}

TEST(Params, OverrideErrorsNameTheOverride) {
  const auto m = message_of("", {"physics.Ca=abc"});
  EXPECT_NE(m.find("--set physics.Ca"), std::string::npos) << m;
  EXPECT_NE(message_of("", {"nokey"}).find("key=value"), std::string::npos);
}

TEST(Params, MissingFile) {
  try {
    io::load_params(registry(), "/nonexistent/cfg.toml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cfg.toml"), std::string::npos);
  }
}

TEST(Params, TomlRoundTrip) {
  const auto p = io::parse_params(registry(), "physics.Ca = 0.123456789012345678\nmodel.name = \"polar\"\n", "a");
  const auto q = io::parse_params(registry(), p.to_toml(), "b");
  EXPECT_EQ(p.values(), q.values());
}
