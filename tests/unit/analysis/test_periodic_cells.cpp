// A simulation-like frame in a periodic (rectangular) box: smooth tanh phase
// fields, cells straddling the boundary, neighbours across it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "cellfield/analysis/cell_analysis.hpp"
#include "synthetic.hpp"
#include "with_threads.hpp"

using namespace cellfield;

namespace {

constexpr int kNx = 120, kNy = 104, kCols = 10, kRows = 10;

// The six nearest sites under the minimum image: the Voronoi neighbours of a
// (nearly) hexagonal lattice.
std::set<int> lattice_neighbours(const std::vector<std::array<double, 2>>& s, int i, double h) {
  std::vector<std::pair<double, int>> d;
  for (int j = 0; j < int(s.size()); ++j) {
    if (j == i) continue;
    double dx = s[j][0] - s[i][0], dy = s[j][1] - s[i][1];
    dx -= kNx * std::round(dx / kNx);
    dy -= kNy * std::round(dy / kNy);
    d.emplace_back(std::hypot(dx, dy), j);
  }
  std::sort(d.begin(), d.end());
  std::set<int> out;
  for (int k = 0; k < 6; ++k) out.insert(d[std::size_t(k)].second);
  return out;
}

}  // namespace

class PeriodicFrame : public ::testing::TestWithParam<double> {};

TEST_P(PeriodicFrame, NeighboursAcrossThePeriodicBoundary) {
  const double gap = GetParam();  // in grid points, between the phi = 0 lines
  const double h = 0.5;
  // Offsets put whole rows and columns of cells across x = 0 and y = 0.
  const auto sites = synth::periodic_hex_sites(kCols, kRows, kNx, kNy, 5.5, 3.3);
  const io::Frame f = synth::periodic_voronoi_frame(kNx, kNy, sites, h, 1.0, 12, gap);
  analysis::CellAnalysisOptions opts;
  opts.topology.max_gap = 2.0 * h;  // 2 grid spacings
  const auto fa = analysis::analyze_frame(f, opts);
  int straddling = 0, across = 0;
  for (int i = 0; i < int(f.cells.size()); ++i) {
    const auto& p = f.cells[std::size_t(i)].patch;
    straddling += p.ox < 0 || p.oy < 0 || p.ox + p.w > kNx || p.oy + p.h > kNy;
    const std::set<int> want = lattice_neighbours(sites, i, h);
    const auto& got = fa.topology.neighbours[std::size_t(i)];
    EXPECT_EQ(std::set<int>(got.begin(), got.end()), want) << "cell " << i;
    for (int j : got)
      across += std::abs(sites[std::size_t(j)][0] - sites[std::size_t(i)][0]) > kNx / 2.0 ||
                std::abs(sites[std::size_t(j)][1] - sites[std::size_t(i)][1]) > kNy / 2.0;
    EXPECT_FALSE(fa.shapes[std::size_t(i)].geometry.on_border);
    // Periodic-aware centre of mass: the site, wrapped, in length units.
    analysis::Vec2 site{sites[std::size_t(i)][0] * h, sites[std::size_t(i)][1] * h};
    const analysis::Vec2 d = analysis::displacement(site, fa.shapes[std::size_t(i)].geometry.com, f.grid);
    EXPECT_LT(std::hypot(d[0], d[1]), 0.1 * h) << "cell " << i;
    EXPECT_GE(fa.shapes[std::size_t(i)].geometry.com[0], 0);
    EXPECT_LT(fa.shapes[std::size_t(i)].geometry.com[0], f.grid.lx());
  }
  EXPECT_GE(straddling, 10);
  EXPECT_GE(across, 40);  // neighbour pairs whose sites lie on opposite sides
  // Every junction of the lattice is a three-fold vertex: 2 per cell.
  EXPECT_EQ(fa.topology.vertices.size(), 2 * f.cells.size());
  for (const auto& v : fa.topology.vertices) EXPECT_EQ(v.degree(), 3);
}

INSTANTIATE_TEST_SUITE_P(Gaps, PeriodicFrame, ::testing::Values(0.0, 1.5));

TEST(PeriodicFrame, AreasSumToTheBoxWithoutGaps) {
  const auto sites = synth::periodic_hex_sites(kCols, kRows, kNx, kNy, 5.5, 3.3);
  const io::Frame f = synth::periodic_voronoi_frame(kNx, kNy, sites, 1.0, 1.0, 12, 0.0);
  const auto fa = analysis::analyze_frame(f, {});
  double total = 0;
  for (const auto& s : fa.shapes) total += s.geometry.area;
  // phit = (1 + tanh)/2 of two neighbours sums to one across a shared straight
  // interface (tanh is odd), so the areas tile the box up to the junctions,
  // where three diffuse interfaces overlap (phit = 1/2 each at the vertex).
  // That excess is O(eps^2) per vertex: a few percent here (eps = 1 point).
  EXPECT_NEAR(total, double(kNx) * kNy, 0.03 * kNx * kNy);
  EXPECT_GT(total, double(kNx) * kNy);
  for (const auto& s : fa.shapes) EXPECT_NEAR(s.geometry.area, total / 100, 0.01 * total / 100);
}

TEST(PeriodicFrame, ResultsDoNotDependOnTheThreadCount) {
  const auto sites = synth::periodic_hex_sites(kCols, kRows, kNx, kNy, 5.5, 3.3);
  const io::Frame f = synth::periodic_voronoi_frame(kNx, kNy, sites, 1.0, 1.0, 12, 0.7);
  auto go = [&] { return analysis::analyze_frame(f, {}); };
  const auto one = test::with_threads(1, go), two = test::with_threads(2, go);
  ASSERT_EQ(one.shapes.size(), two.shapes.size());
  for (std::size_t i = 0; i < one.shapes.size(); ++i) {
    EXPECT_EQ(one.shapes[i].geometry.area, two.shapes[i].geometry.area);
    EXPECT_EQ(one.shapes[i].geometry.com, two.shapes[i].geometry.com);
    EXPECT_EQ(one.topology.neighbours[i], two.topology.neighbours[i]);
    EXPECT_EQ(one.psi6[i], two.psi6[i]);
  }
  ASSERT_EQ(one.topology.vertices.size(), two.topology.vertices.size());
  for (std::size_t v = 0; v < one.topology.vertices.size(); ++v)
    EXPECT_EQ(one.topology.vertices[v].position, two.topology.vertices[v].position);
}

TEST(PeriodicFrame, WholeAnalysisOfAMovieDoesNotDependOnTheThreadCount) {
  // Several frames: analyze_cells then analyses a batch of frames in parallel.
  const synth::VectorSource src(synth::translated_lattice_movie(5, 60, 52, 5, 4, 1.0, 1.0, 12, 1.7, 0.5), true);
  auto go = [&] { return analysis::analyze_cells(src, {}); };
  const auto one = test::with_threads(1, go), two = test::with_threads(2, go);
  EXPECT_EQ(io::to_csv(one.cells), io::to_csv(two.cells));
  EXPECT_EQ(io::to_csv(one.vertices), io::to_csv(two.vertices));
  EXPECT_EQ(io::to_csv(one.msd), io::to_csv(two.msd));
  EXPECT_EQ(one.summary.dump(), two.summary.dump());
  EXPECT_EQ(one.summary["n_frames"], 5);
}

// Two square cells of 10 x 10 points on a periodic 40 x 30 grid, one straddling
// the corner; they share a 4 x 6 block (the second also wraps onto the first's
// columns). Covered: 200 - 24 points; two or more: 24 points.
TEST(FrameCoverage, CountsCoveredAndOverlappingPointsAcrossThePeriodicBoundary) {
  io::Frame f;
  f.grid.nx = 40;
  f.grid.ny = 30;
  f.grid.h = 0.5;
  f.grid.periodic = true;
  auto square = [](int ox, int oy) {
    io::CellRecord c;
    c.patch = {ox, oy, 14, 14};
    c.phi.assign(14 * 14, -1.0f);
    for (int b = 2; b < 12; ++b)
      for (int a = 2; a < 12; ++a) c.phi[std::size_t(b) * 14 + a] = 0.9f;
    return c;
  };
  // Cell 0 covers x in [-5, 5), y in [-4, 6) (wrapped: x in 35..39, 0..4).
  f.cells.push_back(square(-7, -6));
  // Cell 1 covers x in [1, 11), y in [0, 10): shares x in [1, 5), y in [0, 6).
  f.cells.push_back(square(-1, -2));
  f.cells[1].label = 1;
  const analysis::Coverage c = analysis::frame_coverage(f);
  const double total = 40.0 * 30.0;
  EXPECT_DOUBLE_EQ(c.overlap, 24.0 / total);
  EXPECT_DOUBLE_EQ(c.covered, (200.0 - 24.0) / total);
  // A bounded grid drops the points outside it: cell 0 keeps x, y >= 0 only.
  f.grid.periodic = false;
  const analysis::Coverage b = analysis::frame_coverage(f);
  EXPECT_DOUBLE_EQ(b.overlap, 24.0 / total);
  EXPECT_DOUBLE_EQ(b.covered, (5.0 * 6.0 + 100.0 - 24.0) / total);
  // A confinement's mask: only its points count, above and below the line.
  // Allowed: x < 20 (600 points), which holds both cells' points on the
  // bounded grid (30 + 100 - 24 covered, 24 twice).
  f.allowed.assign(std::size_t(40 * 30), 0);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 20; ++x) f.allowed[std::size_t(y) * 40 + x] = 1;
  const analysis::Coverage m = analysis::frame_coverage(f);
  EXPECT_DOUBLE_EQ(m.overlap, 24.0 / 600.0);
  EXPECT_DOUBLE_EQ(m.covered, (5.0 * 6.0 + 100.0 - 24.0) / 600.0);
}
