// One code path for simulations and images: a trajectory written with the
// solver's HDF5 format goes through open_frame_source into the cell analysis.
#include <gtest/gtest.h>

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
