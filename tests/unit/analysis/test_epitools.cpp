// The real segmented epithelium from EpiTools against EpiTools' own table.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/io/label_image.hpp"

using namespace cellfield;

namespace {

const std::string kDir = std::string(CELLFIELD_SHARED_DATA) + "/epitools/";
const std::string kImage = kDir + "test_image-projected-segmented.tif";
const std::string kTable = kDir + "test_image-projected-segmented-stats.csv";

struct RefCell {
  double area;
  int neighbours;
};

std::map<int, RefCell> read_reference() {
  std::ifstream in(kTable);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "frame,label,area,perimeter,orientation,neighbours");
  std::map<int, RefCell> ref;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f[6];
    for (auto& s : f) std::getline(ss, s, ',');
    ref[std::stoi(f[1])] = {std::stod(f[2]), std::stoi(f[5])};
  }
  return ref;
}

class EpiTools : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kImage) || !std::filesystem::exists(kTable))
      GTEST_SKIP() << "EpiTools sample data not found in " << kDir;
    image = io::read_label_image(kImage);
    frame = io::frame_from_labels(image, {}, 0, kImage);
    fa = analysis::analyze_frame(frame, {});
    ref = read_reference();
  }
  io::LabelImage image;
  io::Frame frame;
  analysis::FrameAnalysis fa;
  std::map<int, RefCell> ref;
};

}  // namespace

TEST_F(EpiTools, AreasEqualTheTable) {
  ASSERT_EQ(frame.cells.size(), ref.size());
  for (std::size_t i = 0; i < frame.cells.size(); ++i) {
    const int label = frame.cells[i].label;
    ASSERT_TRUE(ref.count(label)) << label;
    EXPECT_NEAR(fa.shapes[i].geometry.area, ref[label].area, 1e-9) << "label " << label;
  }
}

TEST_F(EpiTools, NeighboursAgreeWithFourConnectivityExceptCornerContacts) {
  // Independent of the triangulation: count the pixel edges each label pair
  // shares (4-connectivity, what EpiTools' column counts).
  std::map<std::pair<int, int>, int> shared;
  for (int y = 0; y < image.ny; ++y)
    for (int x = 0; x < image.nx; ++x) {
      const int a = int(image.at(x, y));
      const int right = x + 1 < image.nx ? int(image.at(x + 1, y)) : 0;
      const int down = y + 1 < image.ny ? int(image.at(x, y + 1)) : 0;
      for (int b : {right, down})
        if (a && b && a != b) ++shared[{std::min(a, b), std::max(a, b)}];
    }
  std::map<int, int> four_conn, one_pixel;
  for (const auto& [pair, n] : shared) {
    ++four_conn[pair.first];
    ++four_conn[pair.second];
    if (n == 1) {
      ++one_pixel[pair.first];
      ++one_pixel[pair.second];
    }
  }
  // Our reading of EpiTools' column is right: it is the 4-connected adjacency.
  for (const auto& [label, r] : ref) EXPECT_EQ(four_conn[label], r.neighbours) << "label " << label;

  std::map<int, std::set<int>> ours;
  for (std::size_t i = 0; i < frame.cells.size(); ++i)
    for (int j : fa.topology.neighbours[i]) ours[frame.cells[i].label].insert(frame.cells[std::size_t(j)].label);
  int explained = 0;
  for (const auto& [label, r] : ref) {
    const int q = int(ours[label].size());
    if (q == r.neighbours) continue;
    // Every disagreement is a corner contact: the two cells share exactly one
    // pixel edge, which 4-connectivity counts and a membrane criterion does
    // not. So q plus the number of such contacts is EpiTools' count.
    EXPECT_EQ(q + one_pixel[label], r.neighbours) << "label " << label;
    ++explained;
  }
  // The pair-level statement behind it.
  for (const auto& [pair, n] : shared) {
    const bool nb = ours[pair.first].count(pair.second) > 0;
    EXPECT_EQ(nb, n >= 2) << pair.first << "-" << pair.second << " share " << n << " pixel edges";
    EXPECT_EQ(nb, ours[pair.second].count(pair.first) > 0);
  }
  // No diagonal-only (8-connected) contact is a neighbour either.
  for (const auto& [label, set] : ours)
    for (int other : set) EXPECT_TRUE(shared.count({std::min(label, other), std::max(label, other)}));
  EXPECT_GT(explained, 0) << "the image is known to contain one-pixel contacts";
}

TEST_F(EpiTools, BorderCellsAreThoseNearTheImageEdge) {
  for (std::size_t i = 0; i < frame.cells.size(); ++i) {
    int dmin = 1 << 30;
    for (int y = 0; y < image.ny; ++y)
      for (int x = 0; x < image.nx; ++x)
        if (int(image.at(x, y)) == frame.cells[i].label)
          dmin = std::min({dmin, x, y, image.nx - 1 - x, image.ny - 1 - y});
    // Default: a pixel of the cell within 1 pixel + max_gap (2) of the edge.
    EXPECT_EQ(fa.shapes[i].geometry.on_border, dmin < 3) << "label " << frame.cells[i].label;
  }
}

TEST_F(EpiTools, VerticesAreJunctionsOfThreeOrMoreCells) {
  ASSERT_FALSE(fa.topology.vertices.empty());
  for (const auto& v : fa.topology.vertices) {
    EXPECT_GE(v.degree(), 3);
    // Every cell of a vertex has a pixel within a few pixels of it.
    for (int c : v.cells) {
      double dmin = 1e9;
      const auto& cell = frame.cells[std::size_t(c)];
      for (int b = 0; b < cell.patch.h; ++b)
        for (int a = 0; a < cell.patch.w; ++a)
          if (cell.at(a, b) > 0)
            dmin = std::min(dmin, std::hypot(cell.patch.ox + a - v.position[0], cell.patch.oy + b - v.position[1]));
      EXPECT_LT(dmin, 3.0);
    }
  }
}
