// One code path for simulations and images: a trajectory written with the
// solver's HDF5 format goes through open_frame_source into the cell analysis.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/trajectory.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"

using namespace cellfield;

TEST(AnalyzeTrajectory, PeriodicLatticeThroughTheTrajectoryFormat) {
  synth::TempDir tmp;
  const std::string path = tmp.file("run.h5");
  const int nx = 120, ny = 104, half = 12;
  const double h = 0.5, dt = 0.25, shift = 3.0;  // grid points per frame
  {
    io::TrajectoryWriter w(path, synth::periodic_layout(nx, ny, h, 100, half), io::Params{});
    for (int k = 0; k < 3; ++k) {
      const auto sites = synth::periodic_hex_sites(10, 10, nx, ny, 5.5 + k * shift, 3.3);
      io::Frame f = synth::periodic_voronoi_frame(nx, ny, sites, h, 1.0, half);
      f.time = k * dt;
      f.step = k * 10;
      f.index = k;
      w.append(f);
    }
    w.close();
  }
  ASSERT_TRUE(io::is_cellfield_trajectory(path));
  const auto src = io::open_frame_source(path);
  ASSERT_TRUE(src->is_simulation());
  ASSERT_EQ(src->n_frames(), 3);
  const auto res = analysis::analyze_cells(*src, {});
  EXPECT_EQ(res.summary["n_cells"], 300);
  EXPECT_EQ(res.summary["n_cells_used"], 300);  // periodic: no border
  EXPECT_EQ(res.summary["P_q"]["6"], 1.0);
  EXPECT_EQ(res.summary["mu"], 0.0);
  EXPECT_EQ(res.summary["phase"], "solid");
  EXPECT_EQ(res.summary["n_rosettes"], 0);
  for (std::size_t r = 0; r < res.cells.n_rows(); ++r) {
    EXPECT_EQ(res.cells.number(r, "track"), res.cells.number(r, "label"));
    if (res.cells.number(r, "frame") > 0) {
      EXPECT_NEAR(res.cells.number(r, "vx"), shift * h / dt, 1e-3);
    }
  }
}

// frames.csv: each frame's statistics, checked against the cells table of the
// same analysis (an independent count) and, pooled, against the summary. Frame
// 0 is a hexagonal tiling (q = 6 everywhere), frame 1 the same sites jittered
// (a disordered tiling, mu > 0).
TEST(AnalyzeTrajectory, FramesTableGivesThePooledStatistics) {
  synth::TempDir tmp;
  const std::string path = tmp.file("run.h5");
  const int nx = 120, ny = 104, half = 12;
  const double h = 0.5;
  {
    io::TrajectoryWriter w(path, synth::periodic_layout(nx, ny, h, 100, half), io::Params{});
    for (int k = 0; k < 2; ++k) {
      auto sites = synth::periodic_hex_sites(10, 10, nx, ny, 5.5, 3.3);
      if (k == 1) {
        std::uint32_t state = 12345;  // a fixed jitter of up to 0.3 of the spacing
        auto next = [&] { return (state = state * 1664525u + 1013904223u) / 4294967296.0 - 0.5; };
        for (auto& s : sites) {
          s[0] = std::fmod(s[0] + 0.6 * 12.0 * next() + nx, double(nx));
          s[1] = std::fmod(s[1] + 0.6 * 10.4 * next() + ny, double(ny));
        }
      }
      io::Frame f = synth::periodic_voronoi_frame(nx, ny, sites, h, 1.0, half);
      f.time = 0.5 * k;
      f.step = k;
      f.index = k;
      w.append(f);
    }
    w.close();
  }
  const auto src = io::open_frame_source(path);
  const auto res = analysis::analyze_cells(*src, {});
  const io::Table& fr = res.frames;
  ASSERT_EQ(fr.n_rows(), 2u);
  // Independently from cells.csv: per frame, mean q and <(q - 6)^2>.
  double q[2] = {0, 0}, q6[2] = {0, 0}, ar[2] = {0, 0};
  int n[2] = {0, 0};
  for (std::size_t r = 0; r < res.cells.n_rows(); ++r) {
    const int k = int(res.cells.number(r, "frame")), qq = int(res.cells.number(r, "q"));
    q[k] += qq, q6[k] += (qq - 6) * (qq - 6), ar[k] += res.cells.number(r, "aspect_ratio"), ++n[k];
  }
  long vertices = 0;
  double covered = 0, overlap_max = 0, used = 0, mu_pooled = 0;
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(fr.number(k, "frame"), double(k));
    EXPECT_EQ(fr.number(k, "time"), 0.5 * double(k));
    EXPECT_EQ(fr.number(k, "n_cells"), 100);
    EXPECT_EQ(fr.number(k, "n_cells_used"), n[k]);
    EXPECT_NEAR(fr.number(k, "mean_q"), q[k] / n[k], 1e-12);
    EXPECT_NEAR(fr.number(k, "mu"), q6[k] / n[k], 1e-12);
    EXPECT_NEAR(fr.number(k, "mean_aspect_ratio"), ar[k] / n[k], 1e-12);
    EXPECT_EQ(fr.number(k, "cells_in_pieces"), 0);
    EXPECT_GT(fr.number(k, "covered_fraction"), 0.5);
    EXPECT_LE(fr.number(k, "covered_fraction"), 1.0);
    vertices += long(fr.number(k, "n_vertices"));
    covered += fr.number(k, "covered_fraction");
    overlap_max = std::max(overlap_max, fr.number(k, "overlap_fraction"));
    used += fr.number(k, "n_cells_used");
    mu_pooled += fr.number(k, "mu") * fr.number(k, "n_cells_used");
  }
  EXPECT_EQ(fr.number(0, "mu"), 0.0);  // the hexagonal tiling
  EXPECT_EQ(fr.number(0, "mean_q"), 6.0);
  EXPECT_GT(fr.number(1, "mu"), 0.1);                   // the jittered one (0.2)
  EXPECT_TRUE(std::isnan(fr.number(0, "mean_speed")));  // no velocity on the first frame
  EXPECT_GT(fr.number(1, "mean_speed"), 0.0);
  // Pooled: the summary's figures.
  EXPECT_NEAR(mu_pooled / used, double(res.summary["mu"]), 1e-12);
  EXPECT_NEAR(covered / 2, double(res.summary["covered_fraction"]), 1e-12);
  EXPECT_EQ(overlap_max, double(res.summary["overlap_fraction_max"]));
  EXPECT_EQ(vertices, long(res.summary["n_vertices"]));
}
