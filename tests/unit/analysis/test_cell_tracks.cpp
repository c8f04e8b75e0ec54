// Cells across frames: overlap matching for label movies, identities for
// simulations, velocities from centre-of-mass displacement, MSD.
#include <gtest/gtest.h>

#include <cmath>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/analysis/tracks.hpp"
#include "cellfield/io/label_image.hpp"
#include "synthetic.hpp"

using namespace cellfield;

namespace {

// The square grid shifted right by `dx` pixels with labels renumbered by `perm`.
io::LabelImage shifted_grid(int dx, const std::vector<std::uint32_t>& perm) {
  const io::LabelImage base = synth::square_grid(4, 3, 10, 2, 6);
  io::LabelImage out = base;
  std::fill(out.labels.begin(), out.labels.end(), 0);
  for (int y = 0; y < base.ny; ++y)
    for (int x = 0; x < base.nx; ++x) {
      const std::uint32_t l = base.at(x, y);
      if (l && x + dx < base.nx) out.labels[std::size_t(y) * base.nx + x + dx] = perm[l - 1];
    }
  return out;
}

}  // namespace

TEST(CellTracks, OverlapMatchingFollowsRenumberedCells) {
  std::vector<std::uint32_t> id(12), rev(12);
  for (std::uint32_t i = 0; i < 12; ++i) id[i] = i + 1, rev[i] = 12 - i;
  io::ImageOptions opt;
  opt.pixel_size = 0.5;
  opt.frame_interval = 2.0;
  const io::Frame f0 = io::frame_from_labels(shifted_grid(0, id), opt, 0, "movie");
  const io::Frame f1 = io::frame_from_labels(shifted_grid(3, rev), opt, 1, "movie");
  const std::vector<int> m = analysis::match_by_overlap(f0, f1);
  ASSERT_EQ(m.size(), 12u);
  for (std::size_t n = 0; n < 12; ++n) {
    // f1's cell with label L is f0's cell with label 13 - L.
    ASSERT_GE(m[n], 0);
    EXPECT_EQ(f0.cells[std::size_t(m[n])].label, 13 - f1.cells[n].label);
  }
  analysis::CellTracker tr(false);
  const auto s0 = tr.add(f0, analysis::frame_shapes(f0, 1.0));
  const auto s1 = tr.add(f1, analysis::frame_shapes(f1, 1.0));
  for (std::size_t n = 0; n < 12; ++n) {
    EXPECT_EQ(s1.track[n], s0.track[std::size_t(m[n])]);
    EXPECT_NEAR(s1.velocity[n][0], 3 * 0.5 / 2.0, 1e-12);  // 3 pixels in one frame interval
    EXPECT_NEAR(s1.velocity[n][1], 0.0, 1e-12);
    EXPECT_TRUE(std::isnan(s0.velocity[n][0]));
  }
  const auto msd = tr.msd();
  ASSERT_EQ(msd.size(), 1u);
  EXPECT_EQ(msd[0].lag, 1);
  EXPECT_DOUBLE_EQ(msd[0].time, 2.0);
  EXPECT_NEAR(msd[0].msd, 1.5 * 1.5, 1e-12);
  EXPECT_EQ(msd[0].n, 12);
}

TEST(CellTracks, SimulationIdentitiesAndPeriodicUnwrapping) {
  // The same periodic lattice translated by 0.4 box widths per frame: tracks
  // keep the labels and velocities do not jump at the boundary.
  const int nx = 60, ny = 52;
  analysis::CellTracker tr(true);
  const double shift = 0.4 * nx, h = 1.0, dt = 0.5;
  std::vector<analysis::CellTracker::Step> steps;
  for (int k = 0; k < 4; ++k) {
    const auto sites = synth::periodic_hex_sites(5, 4, nx, ny, 3.0 + k * shift, 2.0);
    io::Frame f = synth::periodic_voronoi_frame(nx, ny, sites, h, 1.0, 12);
    f.time = k * dt;
    f.index = k;
    steps.push_back(tr.add(f, analysis::frame_shapes(f, 0.0)));
  }
  for (int k = 1; k < 4; ++k)
    for (std::size_t i = 0; i < steps[std::size_t(k)].track.size(); ++i) {
      EXPECT_EQ(steps[std::size_t(k)].track[i], int(i));
      EXPECT_NEAR(steps[std::size_t(k)].velocity[i][0], shift / dt, 0.05);
      EXPECT_NEAR(steps[std::size_t(k)].velocity[i][1], 0.0, 0.05);
    }
  // Ballistic motion: MSD(lag) = (v lag dt)^2, growing past the box size.
  for (const auto& row : tr.msd())
    EXPECT_NEAR(row.msd, std::pow(shift * row.lag, 2), 0.05 * std::pow(shift * row.lag, 2));
}
