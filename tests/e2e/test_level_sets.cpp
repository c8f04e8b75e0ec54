// Compact level sets end to end (docs/file-format.md): a run writes them by
// default, they equal the full run's frames stored compactly, every analysis
// of them agrees with the full trajectory's within the stated tolerance, and
// a run resumed with a larger numerics.patch_size continues with re-embedded
// patches and frames.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <utility>
#include <vector>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/io/trajectory.hpp"
#include "e2e/run_cli.hpp"

using namespace cellfield;
namespace fs = std::filesystem;

namespace {
struct Dir {
  fs::path path = fs::temp_directory_path() / ("cf_level_sets_" + std::to_string(getpid()));
  Dir() {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() { fs::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
};
const char* kConfig =
    "[run]\nt_end = 0.4\n[domain]\nlx = 24.0\nly = 24.0\n[numerics]\npatch_size = 64\n[init]\nn_cells = 9\n"
    "packing = 0.6\nrelax_time = 0.05\n[physics]\nv0 = 2.0\n[output]\ndt = 0.1\ncheckpoint_dt = 0.2\n";
test::CliResult run(const std::string& args) { return test::run_cli(args); }
double bytes_per_cell_frame(const std::string& path) {
  io::TrajectoryReader r(path);
  return double(fs::file_size(path)) / (double(r.n_frames()) * r.layout().n_cells);
}
}  // namespace

TEST(LevelSetsE2E, CompactByDefaultAndAnalysesAgreeWithFull) {
  Dir d;
  const std::string cfg = d.file("cfg.toml");
  std::ofstream(cfg) << kConfig;
  ASSERT_EQ(run("run " + cfg + " -q --threads 1 --out " + d.file("c")).code, 0);
  const auto rf = run("run " + cfg + " -q --threads 1 --set output.level_sets='\"full\"' --out " + d.file("f"));
  ASSERT_EQ(rf.code, 0) << rf.output;
  const std::string tc = d.file("c/trajectory.h5"), tf = d.file("f/trajectory.h5");
  io::TrajectoryReader c(tc), f(tf);
  EXPECT_EQ(c.layout().level_sets, io::LevelSetStorage::compact);
  EXPECT_EQ(c.format_version(), 2);
  EXPECT_EQ(f.layout().level_sets, io::LevelSetStorage::full);
  EXPECT_EQ(f.format_version(), 1);
  ASSERT_EQ(c.n_frames(), 5);
  ASSERT_EQ(f.n_frames(), 5);

  // The run's compact frames are the full run's frames stored compactly (the
  // state does not depend on the storage), bit for bit.
  const std::string conv = d.file("converted.h5");
  {
    io::TrajectoryLayout lay = f.layout();
    lay.level_sets = io::LevelSetStorage::compact;
    lay.level_set_tolerance = c.layout().level_set_tolerance;
    io::TrajectoryWriter w(conv, lay, io::Params{});
    for (int k = 0; k < f.n_frames(); ++k) w.append(f.read(k));
  }
  io::TrajectoryReader cv(conv);
  double max_err = 0;
  for (int k = 0; k < c.n_frames(); ++k) {
    const auto a = c.read(k), b = cv.read(k), full = f.read(k);
    for (std::size_t i = 0; i < a.cells.size(); ++i) {
      ASSERT_TRUE(a.cells[i].phi == b.cells[i].phi) << "frame " << k << " cell " << i;
      for (std::size_t j = 0; j < a.cells[i].phi.size(); ++j)
        max_err = std::max(max_err, std::abs(double(a.cells[i].phi[j]) - full.cells[i].phi[j]));
    }
  }
  std::cout << "max |phi_compact - phi_full| = " << max_err << "; bytes per cell per frame: compact "
            << bytes_per_cell_frame(tc) << ", full " << bytes_per_cell_frame(tf) << "\n";
  EXPECT_LE(max_err, 0.01 + 3.1e-5);  // output.level_set_tolerance + half a quantum
  // 64-point patches hold these cells tightly (the box is about 3/4 of the
  // patch): 2.6 times smaller here (measured), 9 times on the demo's patches.
  EXPECT_LT(fs::file_size(tc) * 2, fs::file_size(tf));

  // The cell analysis: the same cells, vertices and tracks; the numbers agree
  // within a stated fraction of each column's scale (its largest |value|; for
  // S11 and S12 the shape tensor's). Measured with the default tolerance 0.01
  // (at the current solver defaults): x, y 7.1e-6, area 2.7e-3 (7.1e-5 of
  // 38), perimeter 3.7e-6, aspect ratio 3.1e-6, S11/S12 7.1e-3 (2.6e-3 of
  // 2.7), vx, vy 4.7e-5 (2.3e-5 of 2.0), q equal, psi6 2.7e-6. The analysis
  // weighs a point by phit rescaled from the far field plus 0.01 (CellWeight),
  // so the far field the compact form drops weighs nothing in either form;
  // what differs is the values' quantisation inside the box and the far-field
  // value (stored, against the median of the full patch's ring), which scales
  // the areas. (With the plain phit weight the centres differed by 3.7e-4 and
  // the velocities by 3.1e-3.)
  const auto ra = analysis::analyze_cells(c, {}), rb = analysis::analyze_cells(f, {});
  ASSERT_EQ(ra.cells.n_rows(), rb.cells.n_rows());
  ASSERT_EQ(ra.vertices.n_rows(), rb.vertices.n_rows());
  ASSERT_EQ(ra.tracks.n_rows(), rb.tracks.n_rows());
  for (const std::string col : {"label", "track", "on_border"})
    for (std::size_t r = 0; r < ra.cells.n_rows(); ++r) EXPECT_EQ(ra.cells.number(r, col), rb.cells.number(r, col));
  auto scale_of = [&](const std::string& col) {
    double scale = 0;
    for (std::size_t r = 0; r < rb.cells.n_rows(); ++r)
      if (!std::isnan(rb.cells.number(r, col))) scale = std::max(scale, std::abs(rb.cells.number(r, col)));
    return scale;
  };
  const double shape_scale = std::max(scale_of("S11"), scale_of("S12"));
  const std::vector<std::pair<std::string, double>> tolerance = {
      {"x", 1e-6},   {"y", 1e-6},   {"area", 1e-4}, {"perimeter", 1e-5}, {"aspect_ratio", 1e-5},
      {"S11", 3e-3}, {"S12", 3e-3}, {"q", 1e-4},    {"psi6", 1e-5},      {"vx", 1e-4},
      {"vy", 1e-4}};
  for (const auto& [col, rel] : tolerance) {
    const double scale = (col == "S11" || col == "S12") ? shape_scale : scale_of(col);
    double diff = 0;
    for (std::size_t r = 0; r < rb.cells.n_rows(); ++r) {
      const double x = rb.cells.number(r, col), y = ra.cells.number(r, col);
      if (std::isnan(x) || std::isnan(y)) {
        EXPECT_EQ(std::isnan(x), std::isnan(y)) << col << " row " << r;
        continue;
      }
      diff = std::max(diff, std::abs(x - y));
    }
    std::cout << "analysis column " << col << ": max difference " << diff << " (scale " << scale << ")\n";
    EXPECT_LE(diff, rel * std::max(scale, 1e-12)) << col;
  }
  for (std::size_t r = 0; r < ra.vertices.n_rows(); ++r)
    EXPECT_EQ(ra.vertices.number(r, "degree"), rb.vertices.number(r, "degree"));
  EXPECT_EQ(ra.summary["phase"], rb.summary["phase"]);
  EXPECT_EQ(ra.summary["n_cells"], rb.summary["n_cells"]);
  EXPECT_EQ(ra.summary["P_q"], rb.summary["P_q"]);

  // The command-line readers take both forms.
  for (const std::string& t : {tc, tf}) {
    const auto a = run("analyze cells " + t + " --no-figures -q --out " + t + ".cells");
    EXPECT_EQ(a.code, 0) << a.output;
    const auto v = run("export-vtk " + t + " --out " + t + ".vtk");
    EXPECT_EQ(v.code, 0) << v.output;
  }
}

TEST(LevelSetsE2E, ResumeWithALargerPatchContinues) {
  Dir d;
  const std::string cfg = d.file("cfg.toml");
  std::ofstream(cfg) << kConfig;
  const std::string out = d.file("run");
  ASSERT_EQ(run("run " + cfg + " -q --threads 1 --set run.t_end=0.2 --out " + out).code, 0);
  std::vector<io::Frame> before;
  {
    io::TrajectoryReader r(out + "/trajectory.h5");
    for (int k = 0; k < r.n_frames(); ++k) before.push_back(r.read(k));
  }
  ASSERT_EQ(before.size(), 3u);
  const auto r = run("run " + cfg + " -q --threads 1 --resume --set numerics.patch_size=80 --out " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  io::TrajectoryReader t(out + "/trajectory.h5");
  EXPECT_EQ(t.layout().patch_size, 80);
  ASSERT_EQ(t.n_frames(), 5);
  // The frames before the resume, re-embedded: same values at the same grid
  // points, the far-field value around them.
  for (int k = 0; k < 3; ++k) {
    const auto f = t.read(k);
    EXPECT_EQ(f.time, before[k].time);
    for (std::size_t i = 0; i < f.cells.size(); ++i) {
      const auto& o = before[k].cells[i];
      const auto& c = f.cells[i];
      EXPECT_EQ(c.patch.ox, o.patch.ox - 8);
      EXPECT_EQ(c.patch.oy, o.patch.oy - 8);
      for (int b = 0; b < 64; ++b)
        for (int a = 0; a < 64; ++a) ASSERT_EQ(c.phi[std::size_t(b + 8) * 80 + a + 8], o.phi[std::size_t(b) * 64 + a]);
      EXPECT_EQ(c.phi[0], float(io::far_field_value(o.phi.data(), 64)));
      EXPECT_EQ(c.com, o.com);
    }
  }
  // The continued frames: every cell moved on smoothly from its last centre.
  const auto last = t.read(2), next = t.read(3);
  for (std::size_t i = 0; i < last.cells.size(); ++i) {
    const double dx = next.cells[i].com[0] - last.cells[i].com[0], dy = next.cells[i].com[1] - last.cells[i].com[1];
    EXPECT_LT(std::hypot(dx, dy), 0.5) << "cell " << i;  // v0 = 2 over 0.1: at most 0.2 plus the relaxation
  }
  // The checkpoint holds the larger patches.
  const auto cp = io::read_checkpoint(out + "/checkpoint.h5");
  EXPECT_EQ(cp.reals.at("phi").size(), std::size_t(9) * 80 * 80);
}
