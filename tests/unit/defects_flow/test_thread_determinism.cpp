// Same input, same output, whatever the thread count: the defect,
// flow and confinement analyses of a small nematic movie give identical tables
// and summaries with 1 and 2 OpenMP threads. (The cell analysis has the same
// test in test_periodic_cells.cpp, the solver in test_determinism.cpp.)
#include <gtest/gtest.h>

#include <cmath>

#include "cellfield/analysis/defect_flow.hpp"
#include "nematic_synth.hpp"
#include "synthetic.hpp"
#include "with_threads.hpp"

using namespace cellfield;

namespace {

// Tanh ellipses on a hexagonal lattice oriented along a +1/2, -1/2 pair that
// moves, with a vortex-lattice velocity: defects, tracks and flow all non-trivial.
synth::VectorSource nematic_movie() {
  const int nx = 200, ny = 200, half = 9;
  const auto sites = synth::periodic_hex_sites(20, 20, nx, ny, 2.0, 1.0);
  const double k = 2 * M_PI * 2 / nx;
  std::vector<io::Frame> frames;
  for (int f = 0; f < 4; ++f) {
    std::vector<synth::PointDefect> put{{70 + 2.0 * f, 90, 0.5}, {130, 90, -0.5}};
    io::Frame fr;
    fr.grid = {nx, ny, 1.0, true};
    fr.time = 0.5 * f;
    fr.index = f;
    fr.step = f;
    for (std::size_t i = 0; i < sites.size(); ++i) {
      const double x = sites[i][0], y = sites[i][1];
      const double t = synth::director_angle(put, 0.0, x, y);
      io::CellRecord c;
      c.label = int(i);
      const int cx = int(std::floor(x)), cy = int(std::floor(y));
      c.patch = {cx - half, cy - half, 2 * half + 1, 2 * half + 1};
      for (int b = 0; b < c.patch.h; ++b)
        for (int a = 0; a < c.patch.w; ++a) {
          const double dx = c.patch.ox + a - x, dy = c.patch.oy + b - y;
          const double u = dx * std::cos(t) + dy * std::sin(t), v = -dx * std::sin(t) + dy * std::cos(t);
          c.phi.push_back(float(std::tanh((1 - std::hypot(u / 5.5, v / 3.5)) * 3.5)));
        }
      c.com = {x, y};
      c.velocity = {k * std::sin(k * x) * std::cos(k * y), -k * std::cos(k * x) * std::sin(k * y)};
      fr.cells.push_back(std::move(c));
    }
    frames.push_back(std::move(fr));
  }
  return synth::VectorSource(std::move(frames), true);
}

}  // namespace

TEST(ThreadDeterminism, DefectAnalysis) {
  const auto src = nematic_movie();
  auto go = [&] { return analysis::analyze_defects(src, {}); };
  const auto one = test::with_threads(1, go), two = test::with_threads(2, go);
  EXPECT_GT(one.defects.n_rows(), 0u);
  EXPECT_EQ(io::to_csv(one.defects), io::to_csv(two.defects));
  EXPECT_EQ(io::to_csv(one.tracks), io::to_csv(two.tracks));
  EXPECT_EQ(io::to_csv(one.steps), io::to_csv(two.steps));
  EXPECT_EQ(io::to_csv(one.events), io::to_csv(two.events));
  EXPECT_EQ(io::to_csv(one.director), io::to_csv(two.director));
  EXPECT_EQ(one.summary.dump(), two.summary.dump());
}

TEST(ThreadDeterminism, FlowAnalysis) {
  const auto src = nematic_movie();
  auto go = [&] { return analysis::analyze_flow(src, {}); };
  const auto one = test::with_threads(1, go), two = test::with_threads(2, go);
  EXPECT_EQ(io::to_csv(one.correlation), io::to_csv(two.correlation));
  EXPECT_EQ(io::to_csv(one.frames), io::to_csv(two.frames));
  EXPECT_EQ(one.summary.dump(), two.summary.dump());
}
