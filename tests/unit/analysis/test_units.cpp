// Units on the command line: `--pixel-size 0.65um --frame-interval 10min`
// scale lengths and times like the bare numbers did, the tables keep their
// column names, and summary.json records the units; unknown units and
// non-positive values are refused (exit 2) naming the option.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cellfield/io/label_image.hpp"
#include "e2e/run_cli.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"

using namespace cellfield;

namespace {

using Result = test::CliResult;
Result run(const std::string& args) { return test::run_cli(args); }

std::vector<std::string> lines(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::string> v;
  for (std::string l; std::getline(f, l);) v.push_back(l);
  return v;
}

}  // namespace

TEST(Units, PixelSizeAndFrameIntervalWithUnits) {
  synth::TempDir tmp;
  const io::LabelImage img = synth::square_grid(3, 3, 10, 0, 0);
  io::write_label_tiff(tmp.file("movie.tif"), {img, img});
  const Result plain = run("analyze cells " + tmp.file("movie.tif") + " --out " + tmp.file("plain") +
                           " --no-figures --pixel-size 0.65 --frame-interval 10");
  ASSERT_EQ(plain.code, 0) << plain.output;
  const Result units = run("analyze cells " + tmp.file("movie.tif") + " --out " + tmp.file("units") +
                           " --no-figures --pixel-size 0.65um --frame-interval 10min");
  ASSERT_EQ(units.code, 0) << units.output;
  // Same tables, same column names, same numbers.
  EXPECT_EQ(lines(tmp.file("plain/cells.csv")), lines(tmp.file("units/cells.csv")));
  const auto rows = lines(tmp.file("units/cells.csv"));
  EXPECT_EQ(rows[0].rfind("frame,time,label,track,x,y,area,", 0), 0u) << rows[0];
  // Frame 1 at t = 10; the centre of cell 1 at (4.5, 4.5) pixels x 0.65 (2.925
  // in double arithmetic, printed shortest round-trip).
  EXPECT_EQ(rows[10].rfind("1,10,1,", 0), 0u) << rows[10];
  EXPECT_NE(rows[1].find(",2.9250000000000003,2.9250000000000003,"), std::string::npos) << rows[1];
  std::ifstream f(tmp.file("units/summary.json"));
  const auto s = nlohmann::json::parse(f);
  EXPECT_EQ(s["units"]["length"], "um");
  EXPECT_EQ(s["units"]["time"], "min");
  std::ifstream g(tmp.file("plain/summary.json"));
  const auto sp = nlohmann::json::parse(g);
  EXPECT_EQ(sp["units"]["length"], "length units");
  // Aliases and a space.
  ASSERT_EQ(run("analyze cells " + tmp.file("movie.tif") + " --out " + tmp.file("alias") +
                " --no-figures --pixel-size '0.65 micron' --frame-interval 30s")
                .code,
            0);
  std::ifstream h(tmp.file("alias/summary.json"));
  const auto sa = nlohmann::json::parse(h);
  EXPECT_EQ(sa["units"]["length"], "um");
  EXPECT_EQ(sa["units"]["time"], "s");
}

TEST(Units, BadValuesRefused) {
  synth::TempDir tmp;
  io::write_label_tiff(tmp.file("a.tif"), {synth::square_grid(2, 2, 6, 0)});
  const std::string base = "analyze cells " + tmp.file("a.tif") + " --out " + tmp.file("o") + " --no-figures ";
  Result r = run(base + "--pixel-size 0.65furlong");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--pixel-size '0.65furlong': unknown unit 'furlong'"), std::string::npos) << r.output;
  r = run(base + "--frame-interval -3min");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("must be a positive number"), std::string::npos) << r.output;
  r = run(base + "--pixel-size um");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("expected a number"), std::string::npos) << r.output;
}
