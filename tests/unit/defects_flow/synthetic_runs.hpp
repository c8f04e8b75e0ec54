#pragma once
// Trajectories written with io::TrajectoryWriter from constructed tanh
// phase-field cells: the end-to-end tests of the defect and flow apps and the
// analysis references (tests/reference/) read them.
#include <cmath>
#include <string>

#include "cellfield/io/trajectory.hpp"
#include "nematic_synth.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"

namespace cellfield::synth {

// One cell: a tanh ellipse (semi-axes a, b, long axis at angle t) centred at
// (x, y) in grid coordinates, on a patch of 2 half + 1 points.
inline io::CellRecord ellipse_cell(int label, double x, double y, double t, double a, double b, int half, double h) {
  io::CellRecord cell;
  cell.label = label;
  const int cx = int(std::floor(x)), cy = int(std::floor(y));
  cell.patch = {cx - half, cy - half, 2 * half + 1, 2 * half + 1};
  cell.phi.resize(std::size_t(cell.patch.w) * cell.patch.h);
  for (int j = 0; j < cell.patch.h; ++j)
    for (int i = 0; i < cell.patch.w; ++i) {
      const double dx = cell.patch.ox + i - x, dy = cell.patch.oy + j - y;
      const double u = dx * std::cos(t) + dy * std::sin(t), v = -dx * std::sin(t) + dy * std::cos(t);
      const double r = std::hypot(u / a, v / b);
      cell.phi[std::size_t(j) * cell.patch.w + i] = float(std::tanh((1 - r) * b));
    }
  cell.com = {x * h, y * h};
  return cell;
}

// A periodic 200 x 200 box of 400 elongated cells whose long axes follow a
// director field with a +1/2 moving kShift grid points per frame and a fixed
// -1/2; cell velocities of a vortex lattice (two periods across the box).
constexpr int kFrames = 6;
constexpr double kDt = 0.5, kShift = 2.0;  // the +1/2 moves kShift grid points per frame

inline std::string write_periodic_run(const TempDir& tmp) {
  const std::string path = tmp.file("nematic.h5");
  const int nx = 200, ny = 200, half = 9;  // square: the vortex lattice is periodic
  const double h = 1.0;
  const auto sites = periodic_hex_sites(20, 20, nx, ny, 2.0, 1.0);
  const io::TrajectoryLayout layout = periodic_layout(nx, ny, h, int(sites.size()), half);
  io::TrajectoryWriter w(path, layout, io::Params{});
  const double k = 2 * M_PI * 2 / (nx * h);
  for (int f = 0; f < kFrames; ++f) {
    std::vector<PointDefect> put{{70 + kShift * f, 90, 0.5}, {130, 90, -0.5}};
    io::Frame fr;
    fr.grid = layout.grid;
    fr.time = f * kDt;
    fr.index = f;
    fr.step = f;
    for (std::size_t i = 0; i < sites.size(); ++i) {
      const double t = director_angle(put, 0.0, sites[i][0], sites[i][1]);
      io::CellRecord c = ellipse_cell(int(i), sites[i][0], sites[i][1], t, 5.5, 3.5, half, h);
      const double x = c.com[0], y = c.com[1];
      c.velocity = {k * std::sin(k * x) * std::cos(k * y), -k * std::cos(k * x) * std::sin(k * y)};
      fr.cells.push_back(std::move(c));
    }
    w.append(fr);
  }
  w.close();
  return path;
}

}  // namespace cellfield::synth
