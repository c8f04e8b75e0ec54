// Benchmark of analysis II: frames per second of (1) defect detection (shapes,
// nematic field, both detectors) plus tracking for a 100-cell periodic frame,
// and (2) the flow analysis of the same frame (velocity field, vorticity,
// C_w, strain around the +1/2). Run: ./analysis2_bench [seconds per case]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/analysis/correlation.hpp"
#include "cellfield/analysis/defect_tracks.hpp"
#include "cellfield/analysis/defects.hpp"
#include "cellfield/analysis/nematic_field.hpp"
#include "cellfield/analysis/strain.hpp"
#include "cellfield/analysis/velocity_field.hpp"
#include "synthetic.hpp"

using namespace cellfield;
using Clock = std::chrono::steady_clock;

namespace {

// 100 tanh ellipses (10 x 10 lattice on 200 x 200 points, h = 0.5, i.e. a
// 100 x 100 box, cells of radius ~ 5), long axes along a field with a +1/2 and
// a -1/2; velocities of a vortex lattice.
io::Frame make_frame() {
  const int nx = 200, ny = 200, half = 14;
  const double h = 0.5;
  io::Frame f;
  f.grid = {nx, ny, h, true};
  const auto sites = synth::periodic_hex_sites(10, 10, nx, ny, 3.0, 2.0);
  const double k = 2 * M_PI * 2 / (nx * h);
  for (std::size_t i = 0; i < sites.size(); ++i) {
    const double x = sites[i][0], y = sites[i][1];
    const double t = 0.5 * std::atan2(y - 100, x - 70) - 0.5 * std::atan2(y - 100, x - 130);
    io::CellRecord c;
    c.label = int(i);
    c.patch = {int(x) - half, int(y) - half, 2 * half + 1, 2 * half + 1};
    c.phi.resize(std::size_t(c.patch.w) * c.patch.h);
    for (int b = 0; b < c.patch.h; ++b)
      for (int a = 0; a < c.patch.w; ++a) {
        const double dx = c.patch.ox + a - x, dy = c.patch.oy + b - y;
        const double u = dx * std::cos(t) + dy * std::sin(t), v = -dx * std::sin(t) + dy * std::cos(t);
        c.phi[std::size_t(b) * c.patch.w + a] = float(std::tanh((1 - std::hypot(u / 12.0, v / 8.0)) * 8.0));
      }
    const double px = x * h, py = y * h;
    c.velocity = {k * std::sin(k * px) * std::cos(k * py), -k * std::cos(k * px) * std::sin(k * py)};
    f.cells.push_back(std::move(c));
  }
  return f;
}

template <class F>
double frames_per_second(double seconds, F&& f) {
  int n = 0;
  const auto t0 = Clock::now();
  double el = 0;
  do {
    f();
    ++n;
    el = std::chrono::duration<double>(Clock::now() - t0).count();
  } while (el < seconds);
  return n / el;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 3.0;
  const io::Frame frame = make_frame();
  const double margin = analysis::border_margin(frame.grid, analysis::TopologyOptions{}.resolved(frame.grid.h));
  std::size_t found = 0;
  // (1) detection + tracking, one frame at a time (tracking over a window of 10).
  std::vector<std::vector<analysis::Defect>> window;
  std::vector<double> times;
  const double det_fps = frames_per_second(seconds, [&] {
    const auto shapes = analysis::frame_shapes(frame, margin);
    const auto nf = analysis::nematic_field(frame, shapes, {}, false);
    auto d = analysis::find_defects(nf, analysis::DefectMethod::degenerate);
    const auto w = analysis::find_defects(nf, analysis::DefectMethod::winding);
    found = d.size() + w.size();
    window.push_back(std::move(d));
    times.push_back(double(times.size()));
    if (window.size() == 10) {
      analysis::TrackingOptions o;
      o.max_displacement = 5;
      (void)analysis::track_defects(window, times, frame.grid, o);
      window.clear();
      times.clear();
    }
  });
  // (2) flow: shapes, velocity field, vorticity, C_w, nematic + defects, strain.
  long n_strain = 0;
  const double flow_fps = frames_per_second(seconds, [&] {
    const auto shapes = analysis::frame_shapes(frame, margin);
    std::vector<analysis::Vec2> c, v;
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      c.push_back(shapes[i].geometry.com);
      v.push_back({frame.cells[i].velocity[0], frame.cells[i].velocity[1]});
    }
    const double r = analysis::mean_cell_radius(shapes);
    const io::Grid sg = analysis::sampling_grid(frame.grid, 0.25 * r);
    const auto vf = analysis::interpolate_velocity(frame.grid, sg, c, v);
    analysis::RadialCorrelation corr(sg.h);
    corr.add(analysis::vorticity(vf), sg);
    const auto nf = analysis::nematic_field(frame, shapes, {}, false);
    const auto d = analysis::find_defects(nf, analysis::DefectMethod::degenerate);
    analysis::StrainAverager avg;
    n_strain += avg.add(analysis::strain_rate(vf), d);
  });
  std::printf("analysis2_bench: 100 cells, grid %dx%d (h = %g), %zu defects per frame (both methods)\n", frame.grid.nx,
              frame.grid.ny, frame.grid.h, found);
  std::printf("defect detection + tracking: %.1f frames/s (target >= 50)\n", det_fps);
  std::printf("flow analysis:               %.1f frames/s\n", flow_fps);
  return n_strain >= 0 ? 0 : 1;
}
