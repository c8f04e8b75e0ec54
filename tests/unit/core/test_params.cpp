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

// toml11 parses nested arrays and inline tables recursively; about 10000
// levels overflowed the stack (found by fuzz_params). Deeper than 64 levels is
// refused before parsing; brackets in strings and comments do not count.
TEST(Params, DeepNestingRefusedBeforeParsing) {
  const std::string deep = "[physics]\nCa = " + std::string(10000, '[') + std::string(10000, ']') + "\n";
  auto m = message_of(deep);
  EXPECT_NE(m.find("cfg.toml"), std::string::npos) << m;
  EXPECT_NE(m.find("line 2"), std::string::npos) << m;
  EXPECT_NE(m.find("nested deeper than 64 levels"), std::string::npos) << m;
  EXPECT_NE(message_of("physics.Ca = {a = " + std::string(65, '[') + "]}\n").find("nested deeper"), std::string::npos);
  // 64 levels reach toml11 (and are refused as the wrong type).
  m = message_of("physics.Ca = " + std::string(64, '[') + "1" + std::string(64, ']') + "\n");
  EXPECT_EQ(m.find("nested deeper"), std::string::npos) << m;
  EXPECT_NE(m.find("physics.Ca"), std::string::npos) << m;
  // Brackets in comments and strings, with escapes and 4-5 closing quotes.
  const std::string b(100, '[');
  const auto p = io::parse_params(registry(), "# " + b + "\n[physics] # {{{" + b + "\nCa = 0.5\n", "cfg.toml");
  EXPECT_DOUBLE_EQ(p.real("physics.Ca"), 0.5);
  for (const std::string& str :
       {"'" + b + "'", "\"\\\"" + b + "\"", "\"\"\"" + b + "\"\"\"\"\"", "\'\'\'" + b + "\'\'\'\'"}) {
    m = message_of("physics.x = " + str + "\n");
    EXPECT_NE(m.find("unknown key"), std::string::npos) << str << ": " << m;
  }
  // An override that deep is a string, refused for a real key (no crash).
  m = message_of("", {"physics.Ca=" + std::string(10000, '[')});
  EXPECT_NE(m.find("physics.Ca"), std::string::npos) << m.substr(0, 200);
}

// toml11 3.7 calls back() on an empty array when a later dotted key or table
// header goes through its key (`a = []` then `a.b = 1`: SIGSEGV; found by
// fuzz_params). No setting takes an array: empty ones are refused before
// parsing, also with blanks and comments inside; "[]" in a string is text.
TEST(Params, EmptyArrayRefusedBeforeParsing) {
  for (const std::string& toml : {std::string("a = []\na.b = 1\n"), std::string("[x]\na = [ # c\n ]\n[x.a.b]\nc = 1\n"),
                                  std::string("physics.Ca = [\t]\n")}) {
    const auto m = message_of(toml);
    EXPECT_NE(m.find("cfg.toml"), std::string::npos) << toml << ": " << m;
    EXPECT_NE(m.find("empty array"), std::string::npos) << toml << ": " << m;
  }
  EXPECT_NE(message_of("\n\nphysics.Ca = []\n").find("line 3"), std::string::npos);
  EXPECT_NE(message_of("physics.x = \"[]\" # []\n").find("unknown key"), std::string::npos);
  EXPECT_NE(message_of("physics.Ca = [[1], []]\n").find("empty array"), std::string::npos);
  const auto m = message_of("", {"physics.Ca=[]"});
  EXPECT_NE(m.find("physics.Ca"), std::string::npos) << m;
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

// A key declared for one choice of another key (ParamSpec::when_key) is
// reported as unused when set under another choice, with where it was set.
TEST(Params, KeysThatDoNotApplyAreReportedAsUnused) {
  io::ParamRegistry r = registry();
  r.real("polar.Pa", 1.0, 1e-8, 1e8, "1", "elastic parameter").when("model.name", {"polar"});
  r.real("physics.Co", 0.004, 1e-8, 1e8, "1", "confinement number");
  const auto p = io::parse_params(r, "[polar]\nPa = 2.0\n[physics]\nCa = 0.5\n", "cfg.toml", {"physics.Co=0.01"});
  ASSERT_EQ(p.unused().size(), 1u);
  EXPECT_EQ(p.unused()[0].key, "polar.Pa");
  EXPECT_EQ(p.unused()[0].origin, "cfg.toml");
  EXPECT_EQ(p.unused()[0].reason, "it applies only when model.name is \"polar\" (it is \"random\")");
  EXPECT_EQ(p.real("polar.Pa"), 2.0);  // still resolved and stored with the run
  // Under the model it belongs to, nothing is unused; a --set is named as such.
  EXPECT_TRUE(io::parse_params(r, "polar.Pa = 2.0\nmodel.name = \"polar\"\n", "cfg.toml").unused().empty());
  const auto q = io::parse_params(r, "", "cfg.toml", {"polar.Pa=3"});
  ASSERT_EQ(q.unused().size(), 1u);
  EXPECT_EQ(q.unused()[0].origin, "--set polar.Pa");
  // Defaults are never reported; the strict report is one error naming the key.
  EXPECT_TRUE(io::parse_params(r, "", "cfg.toml").unused().empty());
  try {
    io::report_unused(p, /*strict=*/true);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::usage);
    EXPECT_EQ(std::string(e.what()),
              "cfg.toml: key 'polar.Pa' (it applies only when model.name is \"polar\" (it is \"random\")) is not "
              "used (--strict)");
  }
}

// A retired key still loads (old configs, the parameter blocks of old files)
// with its old choices, has no value, and is reported as unused.
TEST(Params, RetiredKeyLoadsAndIsReportedAsUnused) {
  io::ParamRegistry r = registry();
  r.text("domain.boundary", "periodic", {"periodic"}, "boundary").retire("the box is always periodic");
  const auto p = io::parse_params(r, "[domain]\nboundary = \"periodic\"\n", "old.toml");
  EXPECT_FALSE(p.has("domain.boundary"));
  EXPECT_EQ(p.to_toml().find("boundary"), std::string::npos);
  ASSERT_EQ(p.unused().size(), 1u);
  EXPECT_EQ(p.unused()[0].key, "domain.boundary");
  EXPECT_EQ(p.unused()[0].reason, "the box is always periodic");
  EXPECT_NE(io::parse_params(r, "", "cfg.toml").to_toml().find("model"), std::string::npos);
  // A value it never took is still refused.
  try {
    io::parse_params(r, "domain.boundary = \"open\"\n", "old.toml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is not one of: periodic"), std::string::npos) << e.what();
  }
  EXPECT_NE(r.help().find("retired, ignored: the box is always periodic"), std::string::npos);
}
