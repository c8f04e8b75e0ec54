// Figures show the last frame by default (a simulation's frame 0 is its
// initial condition): the contours table of `analyze cells` and the director
// and contours tables of `analyze defects` hold the last frame unless another
// is asked for, and the summaries say which.
#include <gtest/gtest.h>

#include <set>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/analysis/defect_flow.hpp"
#include "synthetic.hpp"

using namespace cellfield;

namespace {

std::vector<io::Frame> movie() {
  std::vector<io::Frame> f;
  for (int k = 0; k < 3; ++k) {
    // A square grid shifted right by k pixels (within its 3-pixel margin).
    const io::LabelImage g = synth::square_grid(4, 4, 10, 1, 3);
    io::LabelImage img = g;
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) img.labels[std::size_t(y) * g.nx + x] = x >= k ? g.at(x - k, y) : 0;
    io::Frame fr = io::frame_from_labels(img, {}, k, "movie");
    f.push_back(std::move(fr));
  }
  return f;
}

std::set<double> frames_in(const io::Table& t) {
  std::set<double> s;
  for (std::size_t r = 0; r < t.n_rows(); ++r) s.insert(t.number(r, "frame"));
  return s;
}

}  // namespace

TEST(FigureFrame, LastFrameByDefaultOrTheOneAskedFor) {
  const synth::VectorSource src(movie(), false);
  const auto last = analysis::analyze_cells(src, {});
  EXPECT_EQ(frames_in(last.contours), std::set<double>{2});
  EXPECT_EQ(last.summary["figure_frame"], 2);
  analysis::CellAnalysisOptions o;
  o.contour_frame = 1;
  const auto one = analysis::analyze_cells(src, o);
  EXPECT_EQ(frames_in(one.contours), std::set<double>{1});
  EXPECT_EQ(one.summary["figure_frame"], 1);
  // Snapshot frames add their contours (and are listed for the figures).
  analysis::CellAnalysisOptions snap;
  snap.snapshot_frames = {0};
  const auto sn = analysis::analyze_cells(src, snap);
  EXPECT_EQ(frames_in(sn.contours), (std::set<double>{0, 2}));
  EXPECT_EQ(sn.summary["snapshot_frames"], nlohmann::json::array({0}));

  const auto d = analysis::analyze_defects(src, {});
  EXPECT_EQ(frames_in(d.contours), std::set<double>{2});
  EXPECT_EQ(d.summary["figure_frame"], 2);
  analysis::DefectAnalysisOptions dopt;
  dopt.figure_frame = 0;
  EXPECT_EQ(frames_in(analysis::analyze_defects(src, dopt).contours), std::set<double>{0});
}
