// Neighbours, vertices and rosettes on constructed label images whose answers
// follow from their construction.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "cellfield/analysis/bond_order.hpp"
#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/io/label_image.hpp"
#include "synthetic.hpp"

using namespace cellfield;

namespace {

struct Result {
  io::Frame frame;
  analysis::FrameAnalysis fa;
};

Result analyse(const io::LabelImage& img, double max_gap = io::kNaN) {
  Result r;
  r.frame = io::frame_from_labels(img, {}, 0, "constructed");
  analysis::CellAnalysisOptions o;
  o.topology.max_gap = max_gap;
  r.fa = analysis::analyze_frame(r.frame, o);
  return r;
}

int n_interior(const Result& r) {
  int n = 0;
  for (const auto& s : r.fa.shapes) n += !s.geometry.on_border;
  return n;
}

// Interior cells of a tiling (gap >= 0) of a lattice: every cell's q and every
// vertex's degree must equal the lattice's.
void expect_tiling(const Result& r, int q, int degree, int min_interior, int min_vertices) {
  EXPECT_GE(n_interior(r), min_interior);
  for (std::size_t i = 0; i < r.fa.shapes.size(); ++i) {
    if (!r.fa.shapes[i].geometry.on_border) {
      EXPECT_EQ(int(r.fa.topology.neighbours[i].size()), q) << "cell " << r.frame.cells[i].label;
    }
  }
  ASSERT_GE(int(r.fa.topology.vertices.size()), min_vertices);
  for (const auto& v : r.fa.topology.vertices)
    EXPECT_EQ(v.degree(), degree) << "vertex at " << v.position[0] << "," << v.position[1];
}

}  // namespace

TEST(CellTopology, HexagonalTilingHasQ6AndDegree3Vertices) {
  const auto sites = synth::hex_sites(200, 180, 20.0, 3.3, 2.1);
  const Result r = analyse(synth::voronoi_labels(200, 180, sites));
  expect_tiling(r, 6, 3, 60, 150);
}

TEST(CellTopology, HexagonalTilingWithTwoPixelGaps) {
  const auto sites = synth::hex_sites(200, 180, 20.0, 3.3, 2.1);
  const io::LabelImage img = synth::voronoi_labels(200, 180, sites, 2.0);
  // The construction really leaves gaps: no two different labels are 4-adjacent.
  for (int y = 0; y < img.ny; ++y)
    for (int x = 0; x + 1 < img.nx; ++x) {
      if (img.at(x, y) && img.at(x + 1, y)) {
        ASSERT_EQ(img.at(x, y), img.at(x + 1, y));
      }
    }
  expect_tiling(analyse(img, 2.0), 6, 3, 60, 150);
}

TEST(CellTopology, SquareGridHasQ4AndOnlyRosettes) {
  for (int gap : {0, 2}) {
    SCOPED_TRACE(gap);
    const Result r = analyse(synth::square_grid(8, 7, 15, gap), 2.0);
    // 6 x 5 interior cells, 7 x 6 interior four-fold corners.
    EXPECT_EQ(n_interior(r), 30);
    expect_tiling(r, 4, 4, 30, 42);
    EXPECT_EQ(r.fa.topology.vertices.size(), 42u);
    // Diagonal cells meet at a point only: never neighbours.
    for (const auto& c : r.fa.topology.contacts) {
      if (c.length >= r.fa.topology.options.min_contact) {
        const int la = r.frame.cells[c.a].label - 1, lb = r.frame.cells[c.b].label - 1;
        EXPECT_EQ(std::abs(la % 8 - lb % 8) + std::abs(la / 8 - lb / 8), 1);
      }
    }
  }
}

TEST(CellTopology, NearbyJunctionsMergeIntoRosettesAtLongerMergeLengths) {
  // 24-pixel bricks, every second row shifted by 4 pixels: along each of the
  // five boundaries between rows the junctions come in pairs 4 pixels apart,
  // 20 pixels from the next pair.
  const io::LabelImage img = synth::brick_wall(8, 6, 24, 24, 4);
  std::map<std::uint32_t, int> count;
  for (auto l : img.labels) ++count[l];
  const double radius = std::sqrt(double(img.labels.size()) / double(count.size()) / M_PI);
  const io::Frame frame = io::frame_from_labels(img, {}, 0, "bricks");
  analysis::CellAnalysisOptions o;
  o.rosette_radius_fractions = {1.5 / radius, 8.0 / radius};  // 1.5 and 8 pixels
  const analysis::FrameAnalysis fa = analysis::analyze_frame(frame, o);
  ASSERT_EQ(fa.extra_merge_lengths.size(), 2u);
  EXPECT_NEAR(fa.extra_merge_lengths[0], 1.5, 1e-12);
  EXPECT_NEAR(fa.extra_merge_lengths[1], 8.0, 1e-12);
  ASSERT_EQ(fa.topology.extra_vertices.size(), 2u);
  // The pairs with x in [40, 160]: 5 per boundary.
  auto degrees = [](const std::vector<analysis::Vertex>& vs) {
    std::map<int, int> d;
    for (const auto& v : vs)
      if (v.position[0] >= 40 && v.position[0] <= 160) ++d[v.degree()];
    return d;
  };
  const std::map<int, int> expect_split{{3, 50}}, expect_merged{{4, 25}};
  EXPECT_EQ(degrees(fa.topology.vertices), expect_split);  // the default, 1.5 pixels
  EXPECT_EQ(degrees(fa.topology.extra_vertices[0]), expect_split);
  EXPECT_EQ(degrees(fa.topology.extra_vertices[1]), expect_merged);
}

TEST(CellTopology, GapsWiderThanMaxGapSeparateCells) {
  const Result r = analyse(synth::square_grid(4, 4, 12, 5), 2.0);
  for (const auto& nb : r.fa.topology.neighbours) EXPECT_TRUE(nb.empty());
  EXPECT_TRUE(r.fa.topology.vertices.empty());
  // ... and a larger max_gap joins them again.
  const Result wide = analyse(synth::square_grid(4, 4, 12, 5), 5.0);
  for (std::size_t i = 0; i < wide.fa.shapes.size(); ++i) EXPECT_GE(wide.fa.topology.neighbours[i].size(), 2u);
}

TEST(CellTopology, OnePixelContactIsNotAMembrane) {
  // Cells 1 and 2 share one pixel edge; cells 3 and 4 touch at a pixel corner;
  // cells 1 and 3 share a membrane of 2 pixels.
  io::LabelImage img;
  img.nx = 30;
  img.ny = 30;
  img.labels.assign(900, 0);
  auto fill = [&](int x0, int y0, int x1, int y1, std::uint32_t l) {
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) img.labels[std::size_t(y) * 30 + x] = l;
  };
  fill(5, 5, 10, 10, 1);
  fill(11, 10, 16, 15, 2);  // edge contact (10,10)|(11,10): one pixel
  fill(5, 11, 6, 16, 3);    // below cell 1, shares x = 5..6: two pixels
  fill(20, 20, 23, 23, 4);
  fill(24, 24, 27, 27, 5);  // corner contact of 4 and 5
  const Result r = analyse(img, 0.0);
  auto nb = [&](int la, int lb) {
    for (std::size_t i = 0; i < r.frame.cells.size(); ++i)
      if (r.frame.cells[i].label == la)
        for (int j : r.fa.topology.neighbours[i])
          if (r.frame.cells[std::size_t(j)].label == lb) return true;
    return false;
  };
  EXPECT_FALSE(nb(1, 2));
  EXPECT_FALSE(nb(4, 5));
  EXPECT_TRUE(nb(1, 3));
  EXPECT_TRUE(nb(3, 1));
}

TEST(BondOrder, PerfectHexagonalLatticeGivesOne) {
  // Exact lattice positions, neighbours = the six nearest sites.
  const double a = 1.7;
  std::vector<analysis::Vec2> pos;
  for (int r = 0; r < 7; ++r)
    for (int c = 0; c < 7; ++c) pos.push_back({c * a + (r % 2) * a / 2, r * a * std::sqrt(3.0) / 2});
  std::vector<std::vector<int>> nbs(pos.size());
  for (std::size_t i = 0; i < pos.size(); ++i)
    for (std::size_t j = 0; j < pos.size(); ++j)
      if (i != j && std::hypot(pos[i][0] - pos[j][0], pos[i][1] - pos[j][1]) < 1.01 * a) nbs[i].push_back(int(j));
  const io::Grid g{100, 100, 1.0, false};
  const auto psi = analysis::bond_order_psi6(pos, nbs, g);
  int full = 0;
  for (std::size_t i = 0; i < pos.size(); ++i) {
    if (nbs[i].size() == 6) {
      EXPECT_NEAR(psi[i], 1.0, 1e-12);
      ++full;
    }
  }
  EXPECT_EQ(full, 25);
  // A square arrangement has exp(6 i k pi/2) = +-1 terms that cancel: psi6 = 0.
  const std::vector<analysis::Vec2> sq = {{0, 0}, {1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  const auto psq = analysis::bond_order_psi6(sq, {{1, 2, 3, 4}, {}, {}, {}, {}}, g);
  EXPECT_NEAR(psq[0], 0.0, 1e-12);
  EXPECT_EQ(psq[1], 0.0);  // no neighbours
}

TEST(BondOrder, PixelHexagonalTilingIsNearlyOne) {
  const auto sites = synth::hex_sites(200, 180, 20.0, 3.3, 2.1);
  const Result r = analyse(synth::voronoi_labels(200, 180, sites));
  // Cells cut by the image edge have shifted centres; judge the cells whose
  // whole neighbourhood is inside.
  int judged = 0;
  for (std::size_t i = 0; i < r.fa.shapes.size(); ++i) {
    bool inner = !r.fa.shapes[i].geometry.on_border;
    for (int j : r.fa.topology.neighbours[i]) inner = inner && !r.fa.shapes[std::size_t(j)].geometry.on_border;
    if (!inner) continue;
    ++judged;
    EXPECT_GT(r.fa.psi6[i], 0.99) << "cell " << r.frame.cells[i].label;
  }
  EXPECT_GE(judged, 30);
}

TEST(CellGeometry, RectangleAreaPerimeterAspectRatioOrientation) {
  // A 20 x 6 rectangle of pixels (plus a second cell so the frame is valid).
  io::LabelImage img = synth::square_grid(1, 1, 1, 0, 0);
  img.nx = 40;
  img.ny = 30;
  img.labels.assign(1200, 0);
  for (int y = 10; y < 16; ++y)
    for (int x = 5; x < 25; ++x) img.labels[std::size_t(y) * 40 + x] = 1;
  img.labels[std::size_t(25) * 40 + 35] = 2;
  io::ImageOptions opt;
  opt.pixel_size = 0.5;
  const io::Frame f = io::frame_from_labels(img, opt, 0, "rect");
  const auto s = analysis::cell_shape(f.cells[0], f, 0.5);
  EXPECT_DOUBLE_EQ(s.geometry.area, 120 * 0.25);
  EXPECT_NEAR(s.geometry.com[0], 14.5 * 0.5, 1e-12);
  EXPECT_NEAR(s.geometry.com[1], 12.5 * 0.5, 1e-12);
  // Second moments of a uniform 20 x 6 rectangle: L^2 / 12.
  EXPECT_NEAR(s.geometry.moment[0], 20.0 * 20 / 12 * 0.25, 1e-9);
  EXPECT_NEAR(s.geometry.moment[2], 6.0 * 6 / 12 * 0.25, 1e-9);
  EXPECT_NEAR(s.geometry.aspect_ratio, 20.0 / 6.0, 1e-9);
  EXPECT_NEAR(s.geometry.orientation, 0.0, 1e-12);
  // The contour passes through pixel-edge midpoints: straight sides of 19 and 5
  // pixels plus four corner cuts of length sqrt(2)/2.
  EXPECT_NEAR(s.geometry.perimeter, (2 * 19 + 2 * 5 + 4 * std::sqrt(0.5)) * 0.5, 1e-9);
  ASSERT_EQ(s.contours.size(), 1u);
  // The shape tensor's positive eigenvector is the long axis (x).
  EXPECT_GT(s.geometry.shape[0], 0);
  EXPECT_NEAR(s.geometry.shape[1], 0, 1e-9);
}

TEST(CellTopology, SkeletonOfAHexagonalTiling) {
  // Membranes one pixel wide (as Tissue Analyzer writes them): a pixel is
  // membrane when its right or lower neighbour belongs to another cell.
  const auto sites = synth::hex_sites(200, 180, 20.0, 3.3, 2.1);
  const io::LabelImage lab = synth::voronoi_labels(200, 180, sites);
  io::LabelImage sk = lab;
  for (int y = 0; y < lab.ny; ++y)
    for (int x = 0; x < lab.nx; ++x) {
      const bool edge =
          (x + 1 < lab.nx && lab.at(x + 1, y) != lab.at(x, y)) || (y + 1 < lab.ny && lab.at(x, y + 1) != lab.at(x, y));
      sk.labels[std::size_t(y) * lab.nx + x] = edge ? 255 : 0;
    }
  ASSERT_TRUE(io::looks_like_skeleton(sk));
  expect_tiling(analyse(io::skeleton_to_labels(sk)), 6, 3, 60, 150);
}
