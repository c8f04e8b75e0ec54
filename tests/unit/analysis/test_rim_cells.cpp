// Cells at the rim of a tissue that does not fill the image, or next to an
// unsegmented hole, face unlabelled background: they are flagged on_border and
// left out of the statistics, so the interior of a hexagonal tissue has
// q = 6 exactly. The rim follows from the construction: a kept cell with a
// dropped lattice neighbour.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/analysis/defect_flow.hpp"
#include "cellfield/io/label_image.hpp"
#include "synthetic.hpp"

using namespace cellfield;

namespace {

struct Island {
  io::LabelImage image;
  std::set<std::uint32_t> rim;       // labels of kept cells with a dropped neighbour
  std::set<std::uint32_t> interior;  // the other kept cells
};

// A hexagonal Voronoi tiling (spacing a, gap g) of which only the cells whose
// site lies within `radius` of the image centre are kept, minus the cell
// nearest to `hole` (when given): everything else is background.
Island island(int n, double a, double gap, double radius, bool hole) {
  const auto sites = synth::hex_sites(n, n, a, 3.3, 2.1);
  Island t;
  t.image = synth::voronoi_labels(n, n, sites, gap);
  const double cx = 0.5 * n, cy = 0.5 * n;
  std::vector<char> keep(sites.size(), 0);
  std::size_t hole_site = sites.size();
  double best = 1e300;
  for (std::size_t i = 0; i < sites.size(); ++i) {
    const double d = std::hypot(sites[i][0] - cx, sites[i][1] - cy);
    keep[i] = d < radius;
    const double dh = std::hypot(sites[i][0] - (cx + 0.3 * radius), sites[i][1] - cy);
    if (hole && dh < best) best = dh, hole_site = i;
  }
  if (hole_site < sites.size()) keep[hole_site] = 0;
  for (auto& l : t.image.labels)
    if (l && !keep[l - 1]) l = 0;
  for (std::size_t i = 0; i < sites.size(); ++i) {
    if (!keep[i]) continue;
    bool dropped_neighbour = false;
    for (std::size_t j = 0; j < sites.size(); ++j)
      if (j != i && std::hypot(sites[i][0] - sites[j][0], sites[i][1] - sites[j][1]) < 1.1 * a && !keep[j])
        dropped_neighbour = true;
    (dropped_neighbour ? t.rim : t.interior).insert(std::uint32_t(i + 1));
  }
  return t;
}

}  // namespace

TEST(RimCells, IslandAndHoleInAHexagonalTissue) {
  for (double gap : {0.0, 2.0}) {
    for (bool hole : {false, true}) {
      SCOPED_TRACE("gap " + std::to_string(gap) + (hole ? ", with a hole" : ""));
      const Island t = island(240, 20.0, gap, 85.0, hole);
      ASSERT_GE(t.interior.size(), 30u);
      ASSERT_GE(t.rim.size(), 20u);
      const io::Frame frame = io::frame_from_labels(t.image, {}, 0, "island");
      analysis::CellAnalysisOptions o;
      const analysis::FrameAnalysis fa = analysis::analyze_frame(frame, o);
      for (std::size_t i = 0; i < frame.cells.size(); ++i) {
        const auto label = std::uint32_t(frame.cells[i].label);
        const bool rim = t.rim.count(label) > 0;
        EXPECT_EQ(fa.rim[i] != 0, rim) << "cell " << label << ", exposed " << fa.topology.exposed_length[i];
        EXPECT_EQ(fa.shapes[i].geometry.on_border, rim) << "cell " << label;
        if (!rim) EXPECT_EQ(fa.topology.neighbours[i].size(), 6u) << "cell " << label;
      }
      // The statistics use the interior cells only: q = 6 exactly.
      std::vector<io::Frame> frames{frame};
      const auto res = analysis::analyze_cells(synth::VectorSource(frames, false), o);
      EXPECT_EQ(res.summary["n_cells_used"].get<std::size_t>(), t.interior.size());
      EXPECT_EQ(res.summary["n_rim_cells"].get<std::size_t>(), t.rim.size());
      EXPECT_DOUBLE_EQ(res.summary["mean_q"].get<double>(), 6.0);
      EXPECT_DOUBLE_EQ(res.summary["mu"].get<double>(), 0.0);
      // --include-border brings the rim back, with its lower q.
      o.include_border = true;
      const auto all = analysis::analyze_cells(synth::VectorSource(frames, false), o);
      EXPECT_LT(all.summary["mean_q"].get<double>(), 5.7);
      // And with rim detection off, the rim cells enter the statistics again.
      o.include_border = false;
      o.rim = analysis::RimCells::off;
      const auto off = analysis::analyze_cells(synth::VectorSource(frames, false), o);
      EXPECT_EQ(off.summary["n_cells_used"].get<std::size_t>(), t.interior.size() + t.rim.size());
    }
  }
}

TEST(RimCells, ConfluentTilingHasNoRim) {
  // Every cell of a tiling that fills the image has neighbours all round:
  // the image-edge rule flags cells, the rim rule none.
  for (double gap : {0.0, 2.0}) {
    const auto sites = synth::hex_sites(200, 180, 20.0, 3.3, 2.1);
    const io::Frame frame = io::frame_from_labels(synth::voronoi_labels(200, 180, sites, gap), {}, 0, "tiling");
    const analysis::FrameAnalysis fa = analysis::analyze_frame(frame, {});
    for (std::size_t i = 0; i < frame.cells.size(); ++i) EXPECT_EQ(fa.rim[i], 0) << gap << " cell " << i;
  }
}

TEST(RimCells, ConfinementLeavesWallCellsOutOfTheInteriorCoordination) {
  // The island inside a circular wall 8 pixels beyond its outermost pixels:
  // the cells along the wall are farther from it than the wall margin
  // (h + max_gap), so only the rim rule can tell that they face empty space.
  const Island t = island(240, 20.0, 2.0, 85.0, false);
  io::Frame f = io::frame_from_labels(t.image, {}, 0, "confined island");
  double rmax = 0;
  for (int y = 0; y < t.image.ny; ++y)
    for (int x = 0; x < t.image.nx; ++x)
      if (t.image.at(x, y)) rmax = std::max(rmax, std::hypot(x - 120.0, y - 120.0));
  f.allowed.assign(std::size_t(t.image.nx) * t.image.ny, 0);
  for (int y = 0; y < t.image.ny; ++y)
    for (int x = 0; x < t.image.nx; ++x)
      f.allowed[std::size_t(y) * t.image.nx + x] = std::hypot(x - 120.0, y - 120.0) <= rmax + 8;
  std::vector<io::Frame> frames{f};
  const auto res = analysis::analyze_confinement(synth::VectorSource(frames, true), {});
  const auto& ci = res.summary["coordination_interior"];
  ASSERT_TRUE(ci.is_object()) << res.summary.dump();
  EXPECT_EQ(ci["n"].get<std::size_t>(), t.interior.size());
  EXPECT_DOUBLE_EQ(ci["mean_q"].get<double>(), 6.0);
  EXPECT_EQ(res.summary["n_wall_cells"].get<std::size_t>(), t.rim.size());
}
