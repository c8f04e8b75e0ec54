// End to end: trajectories written with io::TrajectoryWriter from tanh
// phase-field cells (elongated along a director field with a moving +1/2 and
// a -1/2, velocities of a vortex lattice or a rigid rotation) go through the
// three apps; outputs exist, are finite and agree with the construction.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cellfield/analysis/defect_flow.hpp"
#include "cellfield/io/trajectory.hpp"
#include "nematic_synth.hpp"
#include "synthetic_runs.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"

using namespace cellfield;
using synth::ellipse_cell;
using synth::kDt;
using synth::kFrames;
using synth::kShift;
using synth::write_periodic_run;

namespace {

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  EXPECT_TRUE(f.good()) << path;
  return nlohmann::json::parse(f);
}

int count_lines(const std::string& path) {
  std::ifstream f(path);
  int n = 0;
  std::string line;
  while (std::getline(f, line)) ++n;
  return n;
}

// The rows of a CSV file after its header, each split at the commas.
std::vector<std::vector<std::string>> csv_rows(const std::string& path) {
  std::ifstream f(path);
  EXPECT_TRUE(f.good()) << path;
  std::vector<std::vector<std::string>> rows;
  std::string line, cell;
  std::getline(f, line);
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    rows.emplace_back();
    while (std::getline(ss, cell, ',')) rows.back().push_back(cell);
  }
  return rows;
}

std::string first_line(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  return line;
}

int run_app(const std::string& args) {
  const std::string cmd = std::string(CELLFIELD_EXE) + " " + args + " > /dev/null";
  return std::system(cmd.c_str());
}

}  // namespace

TEST(DefectsFlowEndToEnd, DefectsOfAMovingPairThroughTheApp) {
  synth::TempDir tmp;
  const std::string run = write_periodic_run(tmp);
  const std::string out = tmp.file("defects");
  ASSERT_EQ(run_app("analyze defects " + run + " --out " + out + " --no-figures"), 0);
  EXPECT_EQ(first_line(out + "/defects.csv"), "frame,x,y,charge,axis,track");
  const auto s = read_json(out + "/summary.json");
  for (const char* key :
       {"n_plus", "n_minus", "defect_density", "creation_rate", "mean_speed_plus", "mean_speed_minus"})
    ASSERT_TRUE(s.contains(key)) << key;
  EXPECT_EQ(s["n_plus"], kFrames);
  EXPECT_EQ(s["n_minus"], kFrames);
  EXPECT_EQ(s["n_tracks"], 2);
  EXPECT_EQ(s["n_creations"], 0);
  EXPECT_EQ(s["methods_unmatched"], 0);
  EXPECT_DOUBLE_EQ(s["creation_rate"].get<double>(), 0.0);
  // The +1/2 of the director field moves kShift / kDt; the detected core follows
  // it through the cells (one cell spacing ~ 10 grid points), so a loose bound.
  EXPECT_NEAR(s["mean_speed_plus"].get<double>(), kShift / kDt, 0.35 * kShift / kDt);
  EXPECT_LT(s["mean_speed_minus"].get<double>(), 0.35 * kShift / kDt);
  // Near the +1/2 the -1/2 to its right (+x) adds -(1/2) atan2 ~ -pi/2 to the
  // director angle, so the director is tangential on the +x side: the head
  // points toward +x, the way the +1/2 moves. Every step is head-first.
  EXPECT_EQ(s["head_first_fraction_plus"].get<double>(), 1.0);
  EXPECT_GT(s["mean_cos_motion_plus"].get<double>(), 0.8);
  // 2 defects per frame on 200 x 200.
  EXPECT_NEAR(s["defect_density"].get<double>(), 2.0 / (200 * 200), 1e-12);
  EXPECT_EQ(count_lines(out + "/defects.csv"), 1 + 2 * kFrames);
  EXPECT_GT(count_lines(out + "/director.csv"), 100);
  EXPECT_GT(count_lines(out + "/contours.csv"), 400);
  // The +1/2's one track of kFrames detections is persistent at the bound
  // kFrames and not above it.
  EXPECT_EQ(s["n_steps_plus_persistent"], 0);  // the default bound, 10 detections
  for (const int bound : {kFrames, kFrames + 1}) {
    const std::string o2 = tmp.file(fmt::format("defects{}", bound));
    ASSERT_EQ(run_app(fmt::format("analyze defects {} --out {} --no-figures --persistent-frames {}", run, o2, bound)),
              0);
    const auto s2 = read_json(o2 + "/summary.json");
    EXPECT_EQ(s2["persistent_frames"], bound);
    EXPECT_EQ(s2["n_steps_plus_persistent"], bound == kFrames ? kFrames - 1 : 0);
    if (bound == kFrames) EXPECT_EQ(s2["head_first_fraction_plus_persistent"].get<double>(), 1.0);
  }
  EXPECT_NE(run_app("analyze defects " + run + " --out " + tmp.file("d1") + " --persistent-frames 1"), 0);
}

TEST(DefectsFlowEndToEnd, EveryNthFrameKeepsTimesAndSpeeds) {
  // Frames 0, 2, 4 of the moving pair: half the frames, the same +1/2 speed
  // (it moves uniformly), measured over twice the frame interval.
  synth::TempDir tmp;
  const std::string run = write_periodic_run(tmp);
  const std::string all = tmp.file("all"), half = tmp.file("half");
  ASSERT_EQ(run_app("analyze defects " + run + " --out " + all + " --no-figures"), 0);
  ASSERT_EQ(run_app("analyze defects " + run + " --out " + half + " --no-figures --every 2"), 0);
  const auto a = read_json(all + "/summary.json"), b = read_json(half + "/summary.json");
  EXPECT_EQ(b["n_frames"], (kFrames + 1) / 2);
  EXPECT_EQ(b["n_plus"], (kFrames + 1) / 2);
  EXPECT_NEAR(b["duration"].get<double>(), 2 * kDt * ((kFrames + 1) / 2 - 1), 1e-12);
  EXPECT_NEAR(b["mean_speed_plus"].get<double>(), kShift / kDt, 0.35 * kShift / kDt);
  EXPECT_NEAR(b["defect_density"].get<double>(), a["defect_density"].get<double>(), 1e-12);
  EXPECT_NE(run_app("analyze defects " + run + " --out " + half + " --every 0 2> /dev/null"), 0);
}

TEST(DefectsFlowEndToEnd, FrameSelectionKeepsTimesAndSpeeds) {
  // Frames 1 to kFrames - 2 of the moving pair: two frames fewer, the
  // uniform +1/2 speed (within the detection's scatter, as above) and the
  // density, the frames' own times, and the selection recorded in the summary.
  synth::TempDir tmp;
  const std::string run = write_periodic_run(tmp);
  const std::string all = tmp.file("all"), cut = tmp.file("cut");
  ASSERT_EQ(run_app("analyze defects " + run + " --out " + all + " --no-figures"), 0);
  ASSERT_EQ(run_app("analyze defects " + run + " --out " + cut + " --no-figures --first-frame 1 --last-frame " +
                    std::to_string(kFrames - 2)),
            0);
  const auto a = read_json(all + "/summary.json"), b = read_json(cut + "/summary.json");
  EXPECT_EQ(b["n_frames"], kFrames - 2);
  EXPECT_EQ(b["n_plus"], kFrames - 2);
  EXPECT_NEAR(b["duration"].get<double>(), kDt * (kFrames - 3), 1e-12);
  EXPECT_NEAR(b["mean_speed_plus"].get<double>(), kShift / kDt, 0.35 * kShift / kDt);
  EXPECT_NEAR(b["defect_density"].get<double>(), a["defect_density"].get<double>(), 1e-12);
  EXPECT_EQ(b["frames_selected"]["first"], 1);
  EXPECT_EQ(b["frames_selected"]["last"], kFrames - 2);
  EXPECT_EQ(a["frames_selected"]["last"], -1);
}

TEST(DefectsFlowEndToEnd, FlowOfAVortexLatticeThroughTheApp) {
  synth::TempDir tmp;
  const std::string run = write_periodic_run(tmp);
  const std::string out = tmp.file("flow");
  ASSERT_EQ(run_app("analyze flow " + run + " --out " + out + " --no-figures"), 0);
  EXPECT_EQ(first_line(out + "/vorticity_correlation.csv"), "r,C");
  const auto s = read_json(out + "/summary.json");
  ASSERT_TRUE(s.contains("vorticity_min_r"));
  ASSERT_TRUE(s.contains("n_defects_in_strain_average"));
  const double k = 2 * M_PI * 2 / 200.0;
  const double theory = 3.8317059702075125 / (std::sqrt(2.0) * k);
  EXPECT_NEAR(s["vorticity_min_r"].get<double>(), theory, 0.05 * theory);
  EXPECT_EQ(s["n_defects_in_strain_average"], kFrames);  // one +1/2 per frame
  EXPECT_TRUE(std::ifstream(out + "/strain.h5").good());
  EXPECT_EQ(count_lines(out + "/strain_map.csv"), 1 + 16 * 16);
}

TEST(DefectsFlowEndToEnd, RigidRotationInAConfinementThroughTheApp) {
  synth::TempDir tmp;
  const std::string path = tmp.file("disk.h5");
  const int nx = 120, ny = 120, half = 7;
  const double h = 0.5, R = 27, omega = 0.05;
  const double ox = 30, oy = 30;
  io::TrajectoryLayout layout;
  layout.grid = {nx, ny, h, false};
  layout.patch_size = 2 * half + 1;
  layout.model = "random";
  layout.allowed.assign(std::size_t(nx) * ny, 0);
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix)
      layout.allowed[std::size_t(iy) * nx + ix] = std::hypot(ix * h - ox, iy * h - oy) < R;
  std::vector<std::array<double, 2>> sites;
  for (const auto& s : synth::hex_sites(nx, ny, 9.0))
    if (std::hypot(s[0] * h - ox, s[1] * h - oy) < R - 3) sites.push_back(s);
  layout.n_cells = int(sites.size());
  {
    io::TrajectoryWriter w(path, layout, io::Params{});
    for (int f = 0; f < 3; ++f) {
      io::Frame fr;
      fr.grid = layout.grid;
      fr.time = f;
      fr.index = f;
      fr.allowed = layout.allowed;
      for (std::size_t i = 0; i < sites.size(); ++i) {
        io::CellRecord c = ellipse_cell(int(i), sites[i][0], sites[i][1], 0.0, 4.0, 4.0, half, h);
        c.velocity = {-omega * (c.com[1] - oy), omega * (c.com[0] - ox)};
        fr.cells.push_back(std::move(c));
      }
      w.append(fr);
    }
    w.close();
  }
  const std::string out = tmp.file("conf");
  ASSERT_EQ(run_app("analyze confinement " + path + " --out " + out + " --no-figures"), 0);
  const auto s = read_json(out + "/summary.json");
  ASSERT_TRUE(s.contains("mean_angular_velocity"));
  EXPECT_NEAR(s["mean_angular_velocity"].get<double>(), omega, 1e-5 * omega);
  EXPECT_NEAR(s["mean_abs_angular_velocity"].get<double>(), omega, 1e-5 * omega);
  EXPECT_NEAR(s["angular_velocity_persistence"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(s["mean_rigid_rotation_fraction"].get<double>(), 1.0, 1e-6);
  EXPECT_EQ(first_line(out + "/angular_velocity.csv"), "frame,time,angular_velocity,rigid_fraction");
  // Default centre: the centroid of the disk mask.
  EXPECT_NEAR(s["centre"][0].get<double>(), ox, 0.1);
  EXPECT_NEAR(s["centre"][1].get<double>(), oy, 0.1);
  EXPECT_EQ(first_line(out + "/kymograph.csv"), "frame,time,r,v_r,v_theta,n");
  // v_r vanishes in every populated bin; v_theta / r is Omega (bins of width
  // dr: the bin centre differs from the points' mean radius by < dr / 2).
  int rows = 0;
  const double dr = s["dr"].get<double>();
  for (const auto& v : csv_rows(out + "/kymograph.csv")) {
    ASSERT_EQ(v.size(), 6u);
    if (std::stol(v[5]) == 0) continue;
    const double r = std::stod(v[2]), vr = std::stod(v[3]), vt = std::stod(v[4]);
    // (The analysis takes the centres from phi, stored as float: ~1e-5 off the
    // construction's.)
    EXPECT_NEAR(vr, 0, 1e-4 * omega * r);
    EXPECT_NEAR(vt, omega * r, omega * dr / 2 + 1e-4 * omega * r);
    ++rows;
  }
  EXPECT_GT(rows, 10);
  // The profile over the 3 frames: the same rigid rotation in every frame.
  EXPECT_EQ(first_line(out + "/radial_profile.csv"), "r,v_r,v_theta,positive_fraction,n_frames");
  int prows = 0;
  for (const auto& v : csv_rows(out + "/radial_profile.csv")) {
    ASSERT_EQ(v.size(), 5u);
    if (std::stol(v[4]) == 0) continue;
    const double r = std::stod(v[0]), vr = std::stod(v[1]), vt = std::stod(v[2]);
    EXPECT_EQ(std::stol(v[4]), 3);  // every frame carries the cells' velocities
    EXPECT_NEAR(vr, 0, 1e-4 * omega * r);
    EXPECT_NEAR(vt, omega * r, omega * dr / 2 + 1e-4 * omega * r);
    EXPECT_EQ(std::stod(v[3]), 1.0);
    ++prows;
  }
  EXPECT_GT(prows, 10);
  // An explicit centre is used as given.
  ASSERT_EQ(run_app("analyze confinement " + path + " --out " + out + " --no-figures --center 30,30"), 0);
  EXPECT_NEAR(read_json(out + "/summary.json")["centre"][0].get<double>(), 30.0, 1e-12);
  // A malformed centre is a usage error (exit 2) naming the option.
  EXPECT_EQ(
      WEXITSTATUS(run_app("analyze confinement " + path + " --out " + out + " --no-figures --center 30 2>/dev/null")),
      2);
}
