// Defect detection on constructed director fields: both methods (degenerate
// points of S with the sign of delta, winding number around plaquettes) find
// the +1/2 and -1/2 where they were put, with their orientation.
#include <gtest/gtest.h>

#include <cmath>

#include "cellfield/analysis/defects.hpp"
#include "nematic_synth.hpp"
#include "synthetic.hpp"

using namespace cellfield;
using analysis::DefectMethod;

namespace {

constexpr double kDeg = M_PI / 180;

// Expected orientation of each defect of a superposition: near defect k the
// others add a constant to the angle, c_k = c + sum_{j != k} q_j phi_j(r_k).
double local_constant(const std::vector<synth::PointDefect>& d, double c, std::size_t k) {
  double t = c;
  for (std::size_t j = 0; j < d.size(); ++j)
    if (j != k) t += d[j].charge * std::atan2(d[k].y - d[j].y, d[k].x - d[j].x);
  return t;
}

// +1/2 with theta = phi/2 + c: head at pi + 2c. -1/2 with theta = -phi/2 + c:
// arms at 2c/3 + 2 pi k/3.
double expected_axis(double charge, double c) {
  if (charge > 0) return analysis::wrap_angle(M_PI + 2 * c);
  double a = std::fmod(2 * c / 3, 2 * M_PI / 3);
  return a < 0 ? a + 2 * M_PI / 3 : a;
}

void expect_found(const std::vector<analysis::Defect>& found, const std::vector<synth::PointDefect>& put, double c,
                  const io::Grid& g, const char* method) {
  ASSERT_EQ(found.size(), put.size()) << method;
  for (std::size_t k = 0; k < put.size(); ++k) {
    const analysis::Defect* best = nullptr;
    double bd = 1e300;
    for (const auto& d : found) {
      const auto dd = analysis::displacement({put[k].x, put[k].y}, d.position, g);
      const double dist = std::hypot(dd[0], dd[1]);
      if (dist < bd) bd = dist, best = &d;
    }
    ASSERT_NE(best, nullptr);
    // Degenerate points are exact to interpolation error; winding reports the
    // plaquette centre (at most h / sqrt(2) away).
    EXPECT_LT(bd, 0.75 * g.h) << method << " defect " << k;
    EXPECT_EQ(best->charge, put[k].charge) << method << " defect " << k;
    const double want = expected_axis(put[k].charge, local_constant(put, c, k));
    const double period = put[k].charge > 0 ? 2 * M_PI : 2 * M_PI / 3;
    const double err = std::remainder(best->axis - want, period);
    EXPECT_LT(std::abs(err), 3 * kDeg) << method << " defect " << k << " axis " << best->axis << " expected " << want;
  }
}

}  // namespace

TEST(Defects, PlusAndMinusHalfInABoundedField) {
  const io::Grid g{100, 90, 1.0, false};
  // A +1/2 whose head points at 0.6 rad and a -1/2 far from it.
  std::vector<synth::PointDefect> put{{30.3, 40.7, 0.5}, {70.2, 45.1, -0.5}};
  const double head = 0.6;
  // Choose c so that the +1/2 head is at `head`: pi + 2 c_0 = head.
  const double c = (head - M_PI) / 2 - (local_constant(put, 0, 0));
  const auto nf = synth::director_field(g, [&](double x, double y) { return synth::director_angle(put, c, x, y); });
  for (DefectMethod m : {DefectMethod::degenerate, DefectMethod::winding}) {
    const auto found = analysis::find_defects(nf, m);
    expect_found(found, put, c, g, m == DefectMethod::degenerate ? "degenerate" : "winding");
  }
  const auto deg = analysis::find_defects(nf, DefectMethod::degenerate);
  ASSERT_EQ(deg.size(), 2u);
  // The +1/2 head direction is the one asked for (within a few degrees).
  for (const auto& d : deg)
    if (d.charge > 0) {
      EXPECT_NEAR(d.axis, head, 3 * kDeg);
    }
  // delta is positive at the +1/2, negative at the -1/2.
  for (const auto& d : deg) EXPECT_EQ(d.delta > 0, d.charge > 0);
}

TEST(Defects, HeadDirectionOfALoneDefectForManyRotations) {
  const io::Grid g{64, 64, 0.5, false};
  for (double head : {-3.0, -2.0, -0.7, 0.0, 0.4, 1.57, 2.9}) {
    std::vector<synth::PointDefect> put{{15.2, 16.9, 0.5}};
    const double c = (head - M_PI) / 2;
    const auto nf = synth::director_field(g, [&](double x, double y) { return synth::director_angle(put, c, x, y); });
    const auto found = analysis::find_defects(nf, DefectMethod::degenerate);
    ASSERT_EQ(found.size(), 1u);
    EXPECT_NEAR(std::abs(synth::angle_diff(found[0].axis, head)), 0, 2 * kDeg) << head;
    // Head = -div Q: at the head side (one core distance ahead) the director is
    // tangential, perpendicular to the axis; at the tail side it is radial.
    const double x = 15.2 + 3 * std::cos(head), y = 16.9 + 3 * std::sin(head);
    const double t = synth::director_angle(put, c, x, y);
    EXPECT_NEAR(std::abs(std::cos(t - head)), 0, 1e-9);
    const double xt = 15.2 - 3 * std::cos(head), yt = 16.9 - 3 * std::sin(head);
    EXPECT_NEAR(std::abs(std::cos(synth::director_angle(put, c, xt, yt) - head)), 1, 1e-9);
  }
}

TEST(Defects, PairsAcrossThePeriodicBoundary) {
  const io::Grid g{80, 60, 1.0, true};
  // Pair straddling x = 0 (the -1/2 at unwrapped x = -3.6), and pair
  // straddling the corner.
  for (const auto& put : std::vector<std::vector<synth::PointDefect>>{{{2.4, 20.3, 0.5}, {-3.6, 27.7, -0.5}},
                                                                      {{-2.2, -1.7, -0.5}, {3.3, 4.6, 0.5}}}) {
    analysis::Vec2 mid{0.5 * (put[0].x + put[1].x), 0.5 * (put[0].y + put[1].y)};
    const double c = 0.35;
    const auto nf = synth::director_field(
        g, [&](double x, double y) { return synth::director_angle(put, c, x, y); }, mid);
    for (DefectMethod m : {DefectMethod::degenerate, DefectMethod::winding}) {
      const auto found = analysis::find_defects(nf, m);
      expect_found(found, put, c, g, m == DefectMethod::degenerate ? "degenerate" : "winding");
      for (const auto& d : found) {
        EXPECT_GE(d.position[0], 0);
        EXPECT_LT(d.position[0], g.lx());
        EXPECT_GE(d.position[1], 0);
        EXPECT_LT(d.position[1], g.ly());
      }
    }
  }
}

TEST(Defects, MethodsAgreeOnARandomSmoothField) {
  // A smoothed random field has many defects; both methods find the same.
  const io::Grid g{96, 80, 1.0, true};
  analysis::NematicField nf;
  nf.grid = g;
  nf.s11.resize(std::size_t(g.size()));
  nf.s12.resize(std::size_t(g.size()));
  unsigned s = 12345;
  auto rnd = [&] { return (s = s * 1103515245u + 12345u) / double(1u << 31) / 2 - 0.5; };
  for (auto& v : nf.s11) v = rnd();
  for (auto& v : nf.s12) v = rnd();
  analysis::gaussian_smooth({&nf.s11, &nf.s12}, g, 3.0);
  nf.coverage.assign(nf.s11.size(), 1.0);
  nf.valid.assign(nf.s11.size(), 1);
  const auto a = analysis::find_defects(nf, DefectMethod::degenerate);
  const auto b = analysis::find_defects(nf, DefectMethod::winding);
  ASSERT_GT(a.size(), 10u);
  EXPECT_EQ(analysis::count_unmatched(a, b, g, 0.75 * g.h), 0);
  // On a torus the total charge is zero.
  double q = 0;
  for (const auto& d : a) q += d.charge;
  EXPECT_EQ(q, 0.0);
}

// Cells as tanh ellipses on a hexagonal lattice, long axes along a director
// field with one +1/2 and one -1/2: the nematic field of the frame (shape
// tensors, coarse-grained) has the defects near where they were put.
TEST(Defects, FromCellShapes) {
  const int nx = 200, ny = 180;
  const double h = 1.0;
  io::Frame f;
  f.grid = {nx, ny, h, true};
  std::vector<synth::PointDefect> put{{70, 90, 0.5}, {130, 90, -0.5}};
  const analysis::Vec2 mid{100, 90};
  const double c = 0.0;
  const auto sites = synth::periodic_hex_sites(20, 20, nx, ny, 2.0, 1.0);  // ~10 x 9 spacing
  const int half = 9;
  for (std::size_t i = 0; i < sites.size(); ++i) {
    const double t = synth::director_angle(put, c, sites[i][0], sites[i][1]);
    io::CellRecord cell;
    cell.label = int(i);
    const int cx = int(std::floor(sites[i][0])), cy = int(std::floor(sites[i][1]));
    cell.patch = {cx - half, cy - half, 2 * half + 1, 2 * half + 1};
    cell.phi.resize(std::size_t(cell.patch.w) * cell.patch.h);
    for (int b = 0; b < cell.patch.h; ++b)
      for (int a = 0; a < cell.patch.w; ++a) {
        const double dx = cell.patch.ox + a - sites[i][0], dy = cell.patch.oy + b - sites[i][1];
        const double u = dx * std::cos(t) + dy * std::sin(t), v = -dx * std::sin(t) + dy * std::cos(t);
        const double r = std::hypot(u / 5.5, v / 3.5);  // ellipse semi-axes 5.5, 3.5
        cell.phi[std::size_t(b) * cell.patch.w + a] = float(std::tanh((1 - r) * 3.5 / 1.0));
      }
    f.cells.push_back(std::move(cell));
  }
  (void)mid;
  const auto shapes = analysis::frame_shapes(f, 0.0);
  const auto nf = analysis::nematic_field(f, shapes, {}, false);
  EXPECT_NEAR(nf.coarse_length, nf.mean_cell_radius, 1e-12);
  for (DefectMethod m : {DefectMethod::degenerate, DefectMethod::winding}) {
    const auto found = analysis::find_defects(nf, m);
    ASSERT_EQ(found.size(), 2u) << int(m);
    for (const auto& d : found) {
      const synth::PointDefect& p = d.charge > 0 ? put[0] : put[1];
      const auto dd = analysis::displacement({p.x, p.y}, d.position, f.grid);
      EXPECT_LT(std::hypot(dd[0], dd[1]), 5.0);  // half a cell spacing
      if (d.charge > 0) {
        // theta = phi/2 - phi_minus/2 near the +1/2; phi_minus(r_plus) = pi
        // -> head at pi + 2 (-pi/2) = 0.
        EXPECT_LT(std::abs(synth::angle_diff(d.axis, 0.0)), 10 * kDeg) << d.axis;
      }
    }
  }
}
