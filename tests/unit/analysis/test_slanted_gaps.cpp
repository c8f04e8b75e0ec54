// Gaps between cells measured as Euclidean distances between the cells'
// boundaries: a rotated square tiling whose cells are separated by a band of
// width g (g to g + sqrt 2 pixels as the lattice allows, measured between the
// pixel squares) is bridged at --max-gap equal to that gap whatever the angle
// of its membranes, and not one pixel below it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/io/label_image.hpp"

using namespace cellfield;

namespace {

struct RotatedTiling {
  io::LabelImage image;
  std::map<std::uint32_t, std::pair<int, int>> cell;  // label -> lattice index (i, j)
};

// Squares of period P = side + gap rotated by `angle` about the image centre.
// A pixel belongs to a cell when its whole unit square lies inside the cell's
// square shrunk by gap/2 from every membrane line, so the pixel squares of
// two adjacent cells are at least `gap` apart (and at most gap + sqrt 2: the
// band is as narrow as the pixel lattice allows).
RotatedTiling rotated_tiling(int n, double side, double gap, double angle) {
  RotatedTiling t;
  t.image.nx = t.image.ny = n;
  t.image.labels.assign(std::size_t(n) * n, 0);
  const double P = side + gap, c = std::cos(angle), s = std::sin(angle);
  const double x0 = 0.5 * n + 0.37, y0 = 0.5 * n + 0.21;  // no special alignment
  std::map<std::pair<int, int>, std::uint32_t> label_of;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      int ci = 0, cj = 0;
      bool inside = true;
      for (int k = 0; k < 4 && inside; ++k) {
        const double px = x - 0.5 + (k & 1), py = y - 0.5 + (k >> 1);
        const double u = c * (px - x0) + s * (py - y0), v = -s * (px - x0) + c * (py - y0);
        const int i = int(std::floor(u / P)), j = int(std::floor(v / P));
        const double lu = u - i * P, lv = v - j * P;
        if (k == 0) ci = i, cj = j;
        inside = i == ci && j == cj && lu >= gap / 2 && lu <= P - gap / 2 && lv >= gap / 2 && lv <= P - gap / 2;
      }
      if (!inside) continue;
      auto [it, fresh] = label_of.try_emplace({ci, cj}, std::uint32_t(label_of.size() + 1));
      t.image.labels[std::size_t(y) * n + x] = it->second;
      if (fresh) t.cell[it->second] = {ci, cj};
    }
  return t;
}

// Smallest Euclidean distance between the pixel squares of labels a and b.
double pixel_set_distance(const io::LabelImage& img, std::uint32_t a, std::uint32_t b) {
  std::vector<std::pair<int, int>> pa, pb;
  for (int y = 0; y < img.ny; ++y)
    for (int x = 0; x < img.nx; ++x) {
      if (img.at(x, y) == a) pa.emplace_back(x, y);
      if (img.at(x, y) == b) pb.emplace_back(x, y);
    }
  double best = 1e300;
  for (const auto& p : pa)
    for (const auto& q : pb) {
      const double dx = std::max(0, std::abs(p.first - q.first) - 1);
      const double dy = std::max(0, std::abs(p.second - q.second) - 1);
      best = std::min(best, std::hypot(dx, dy));
    }
  return best;
}

}  // namespace

TEST(SlantedGaps, GapIsBridgedAtEveryAngle) {
  const double kDeg = M_PI / 180;
  for (double gap : {2.0, 3.0}) {
    for (double deg : {0.0, 11.0, 22.5, 33.7, 45.0, 56.3, 71.0}) {
      SCOPED_TRACE("gap " + std::to_string(gap) + ", angle " + std::to_string(deg));
      const RotatedTiling t = rotated_tiling(160, 22, gap, deg * kDeg);
      const io::Frame frame = io::frame_from_labels(t.image, {}, 0, "rotated tiling");
      std::map<std::uint32_t, std::size_t> index;
      for (std::size_t k = 0; k < frame.cells.size(); ++k) index[std::uint32_t(frame.cells[k].label)] = k;
      // Cells fully inside the image: none of their pixels on the image edge.
      std::set<std::uint32_t> cut;
      for (int k = 0; k < t.image.nx; ++k)
        for (std::uint32_t l :
             {t.image.at(k, 0), t.image.at(k, t.image.ny - 1), t.image.at(0, k), t.image.at(t.image.nx - 1, k)})
          cut.insert(l);
      auto whole = [&](std::uint32_t l) { return cut.count(l) == 0; };
      // The gaps as built: the Euclidean distance between the pixel squares of
      // every lattice-adjacent pair of whole cells.
      struct Pair {
        std::uint32_t a, b;
        bool adjacent;
        double gap;
      };
      std::vector<Pair> pairs;
      double gmin = 1e300, gmax = 0;
      for (const auto& [la, ija] : t.cell)
        for (const auto& [lb, ijb] : t.cell) {
          if (la >= lb || !whole(la) || !whole(lb)) continue;
          const int d = std::abs(ija.first - ijb.first) + std::abs(ija.second - ijb.second);
          Pair p{la, lb, d == 1, 0};
          if (p.adjacent) {
            p.gap = pixel_set_distance(t.image, la, lb);
            gmin = std::min(gmin, p.gap), gmax = std::max(gmax, p.gap);
          }
          pairs.push_back(p);
        }
      ASSERT_GE(std::count_if(pairs.begin(), pairs.end(), [](const Pair& p) { return p.adjacent; }), 12);
      // The construction: gaps of g up to the pixel lattice, in every
      // direction.
      EXPECT_GE(gmin, gap - 1e-12);
      EXPECT_LE(gmax, gap + std::sqrt(2.0));

      auto neighbours = [&](double max_gap) {
        analysis::CellAnalysisOptions o;
        o.topology.max_gap = max_gap;
        return analysis::analyze_frame(frame, o).topology.neighbours;
      };
      auto is_nb = [&](const std::vector<std::vector<int>>& nb, const Pair& p) {
        const auto& v = nb[index.at(p.a)];
        return std::binary_search(v.begin(), v.end(), int(index.at(p.b)));
      };
      // At --max-gap = the widest gap: every adjacent pair, and no other pair.
      const auto wide = neighbours(gmax);
      for (const Pair& p : pairs) EXPECT_EQ(is_nb(wide, p), p.adjacent) << p.a << " and " << p.b << ", gap " << p.gap;
      // A pixel below the narrowest gap: no two cells are neighbours.
      const auto narrow = neighbours(gmin - 1);
      for (const auto& nb : narrow) EXPECT_TRUE(nb.empty());
    }
  }
}
