// CSV / JSON writers: stable columns, exact numbers, atomic replacement.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame.hpp"
#include "cellfield/io/table.hpp"
#include "temp_dir.hpp"

using namespace cellfield;

namespace {
std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(Tables, CsvFormatsValuesExactly) {
  io::Table t({"frame", "x", "name"});
  t.add_row({std::int64_t(3), 0.1, std::string("plain")});
  t.add_row({std::int64_t(-1), io::kNaN, std::string("with,comma \"q\"")});
  EXPECT_EQ(io::to_csv(t), "frame,x,name\n3,0.1,plain\n-1,nan,\"with,comma \"\"q\"\"\"\n");
  EXPECT_DOUBLE_EQ(t.number(0, "x"), 0.1);
  EXPECT_THROW(t.add_row({std::int64_t(1)}), Error);
  EXPECT_THROW(t.column("missing"), Error);
}

TEST(Tables, DoublesRoundTrip) {
  io::Table t({"v"});
  const double v = 1.0 / 3.0;
  t.add_row({v});
  const std::string csv = io::to_csv(t);
  EXPECT_EQ(std::stod(csv.substr(csv.find('\n') + 1)), v);
}

TEST(Tables, AtomicWriteReplacesAndLeavesNoTemporary) {
  synth::TempDir tmp;
  const std::string path = tmp.file("out.json");
  io::write_json({{"a", 1}}, path);
  io::write_json({{"a", 2}, {"nan", io::kNaN}}, path);
  const auto doc = nlohmann::json::parse(slurp(path));
  EXPECT_EQ(doc["a"], 2);
  EXPECT_TRUE(doc["nan"].is_null());
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(tmp.path())) {
    ++n;
    EXPECT_EQ(e.path().filename(), "out.json");
  }
  EXPECT_EQ(n, 1);
  EXPECT_THROW(io::write_file_atomic(tmp.file("no/such/dir/x.csv"), "x"), Error);
}
