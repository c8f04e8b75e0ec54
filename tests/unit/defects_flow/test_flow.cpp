// Flow analysis on synthetic velocity fields with known answers: the
// vorticity correlation of a vortex lattice, a rigid rotation in a disk, and
// the strain rate around a +1/2 in extensile and contractile friction flows.
#include <gtest/gtest.h>

#include <cmath>

#include "cellfield/analysis/correlation.hpp"
#include "cellfield/analysis/defects.hpp"
#include "cellfield/analysis/kymograph.hpp"
#include "cellfield/analysis/strain.hpp"
#include "cellfield/analysis/velocity_field.hpp"
#include "nematic_synth.hpp"
#include "synthetic.hpp"

using namespace cellfield;
using analysis::Vec2;

namespace {
// First zero of J1 = first minimum of J0.
constexpr double kJ1Zero = 3.8317059702075125;
}  // namespace

// Stream function psi = sin(k x) sin(k y): omega = 2 k^2 psi and the radially
// averaged autocorrelation is J0(sqrt(2) k r), first minimum at j_{1,1} / (sqrt 2 k).
TEST(VorticityCorrelation, VortexLatticeOnTheGrid) {
  for (bool periodic : {true, false}) {
    const io::Grid g{128, 128, 0.5, periodic};
    const double k = 2 * M_PI * 4 / g.lx();
    std::vector<double> w(std::size_t(g.size()));
    for (int iy = 0; iy < g.ny; ++iy)
      for (int ix = 0; ix < g.nx; ++ix)
        w[std::size_t(iy) * g.nx + ix] = 2 * k * k * std::sin(k * ix * g.h) * std::sin(k * iy * g.h);
    analysis::RadialCorrelation c(g.h);
    c.add(w, g);
    const auto r = c.r();
    const auto C = c.normalised();
    EXPECT_DOUBLE_EQ(C[0], 1.0);
    for (std::size_t i = 0; i < r.size(); ++i)
      if (r[i] < 20) {
        // Bounded: pairs only where both points lie in the box, so the overlap
        // is not a whole number of periods (relative error ~ 1 / (k (L - r))).
        EXPECT_NEAR(C[i], std::cyl_bessel_j(0.0, std::sqrt(2.0) * k * r[i]), periodic ? 0.03 : 0.08)
            << r[i] << (periodic ? " periodic" : " bounded");
      }
    const double theory = kJ1Zero / (std::sqrt(2.0) * k);
    EXPECT_NEAR(analysis::first_minimum(r, C), theory, 0.03 * theory) << periodic;
  }
}

TEST(VorticityCorrelation, VortexLatticeFromCellVelocities) {
  const int nx = 160, ny = 160;
  const double h = 0.5;
  const io::Grid fg{nx, ny, h, true};
  const double L = nx * h, k = 2 * M_PI * 3 / L;
  // Cell centres on a (nearly) hexagonal lattice of spacing ~ 2.5.
  const auto sites = synth::periodic_hex_sites(32, 32, nx, ny, 0.3, 0.1);
  std::vector<Vec2> c, v;
  for (const auto& s : sites) {
    const double x = s[0] * h, y = s[1] * h;
    c.push_back({x, y});
    v.push_back({k * std::sin(k * x) * std::cos(k * y), -k * std::cos(k * x) * std::sin(k * y)});
  }
  const io::Grid sg = analysis::sampling_grid(fg, 1.0);
  EXPECT_EQ(sg.nx, 80);
  const auto vf = analysis::interpolate_velocity(fg, sg, c, v);
  for (double x : vf.vx) ASSERT_TRUE(std::isfinite(x));
  const auto w = analysis::vorticity(vf);
  analysis::RadialCorrelation corr(sg.h);
  corr.add(w, sg);
  const double theory = kJ1Zero / (std::sqrt(2.0) * k);
  EXPECT_NEAR(analysis::first_minimum(corr.r(), corr.normalised()), theory, 0.05 * theory);
}

TEST(Kymograph, RigidRotationInADisk) {
  const io::Grid fg{120, 120, 0.5, false};
  const Vec2 o{30, 30};
  const double R = 27, omega = 0.13;
  std::vector<unsigned char> allowed(std::size_t(fg.size()), 0);
  for (int iy = 0; iy < fg.ny; ++iy)
    for (int ix = 0; ix < fg.nx; ++ix)
      allowed[std::size_t(iy) * fg.nx + ix] = std::hypot(ix * fg.h - o[0], iy * fg.h - o[1]) < R;
  std::vector<Vec2> c, v;
  for (const auto& s : synth::hex_sites(120, 120, 5.0)) {
    const double x = s[0] * fg.h, y = s[1] * fg.h;
    if (std::hypot(x - o[0], y - o[1]) > R - 1) continue;
    c.push_back({x, y});
    v.push_back({-omega * (y - o[1]), omega * (x - o[0])});
  }
  const io::Grid sg = analysis::sampling_grid(fg, 1.0);
  const auto vf = analysis::interpolate_velocity(fg, sg, c, v, allowed);
  analysis::KymographBuilder kb(o, 2.0, R);
  kb.add(vf, 0.0);
  kb.add(vf, 1.0);
  const auto& ky = kb.result();
  ASSERT_EQ(ky.rows.size(), 2u);
  int checked = 0;
  for (std::size_t b = 0; b < ky.r.size(); ++b) {
    const double r = ky.r[b];
    if (r < 3 || r > R - 4) continue;  // inside the hull of the centres
    ASSERT_GT(ky.rows[0].n[b], 0);
    // Linear interpolation of a linear field is exact: the bin average of
    // v_theta is Omega times the mean radius of the bin's points.
    EXPECT_NEAR(ky.rows[0].v_theta[b], omega * ky.rows[0].r_mean[b], 1e-9) << r;
    EXPECT_NEAR(ky.rows[0].v_r[b], 0, 1e-9);
    ++checked;
  }
  EXPECT_GT(checked, 8);
  EXPECT_NEAR(analysis::angular_velocity(c, v, o, fg), omega, 1e-12);
  // All of a rigid rotation's motion is rotation; a radial flow has none, and
  // a rotation plus a uniform drift u carries Omega^2 sum r^2 / (Omega^2 sum r^2
  // + N u^2) when the centres' mean lies at the centre (sum r = 0, which the
  // mirrored copy of every centre below ensures).
  EXPECT_NEAR(analysis::rigid_rotation_fraction(c, v, o, fg), 1.0, 1e-12);
  std::vector<analysis::Vec2> radial(c.size()), cs, vs;
  for (std::size_t i = 0; i < c.size(); ++i) radial[i] = {0.3 * (c[i][0] - o[0]), 0.3 * (c[i][1] - o[1])};
  EXPECT_NEAR(analysis::rigid_rotation_fraction(c, radial, o, fg), 0.0, 1e-12);
  const double u = 2.0;
  double r2 = 0;
  for (std::size_t i = 0; i < c.size(); ++i)
    for (const double sgn : {1.0, -1.0}) {
      const analysis::Vec2 d{sgn * (c[i][0] - o[0]), sgn * (c[i][1] - o[1])};
      cs.push_back({o[0] + d[0], o[1] + d[1]});
      vs.push_back({-omega * d[1] + u, omega * d[0]});
      r2 += d[0] * d[0] + d[1] * d[1];
    }
  const double want = omega * omega * r2 / (omega * omega * r2 + double(cs.size()) * u * u);
  EXPECT_NEAR(analysis::rigid_rotation_fraction(cs, vs, o, fg), want, 1e-12);
  EXPECT_GT(want, 0.05);
  EXPECT_LT(want, 0.95);
}

// Friction-dominated active flow of a +1/2, v = -(zeta / gamma) div Q with
// Q = s(r) (n n - I/2), s = tanh(r / rc): v = (zeta / gamma) (s' + s / r) e_head,
// largest at the core. Extensile (zeta > 0) flows toward the head and slows
// down ahead of it: E_yy < 0 at the head in the defect frame; contractile
// flows reverse the sign.
TEST(Strain, ExtensileAndContractileSignatureAtTheHead) {
  const io::Grid fg{160, 160, 0.5, true};
  const Vec2 p{41.3, 38.2};
  const double head = 2.1, rc = 2.0;
  // The defect as the detector reports it, from a director field with that head.
  std::vector<synth::PointDefect> put{{p[0], p[1], 0.5}};
  const double cst = (head - M_PI) / 2;
  // (A lone +1/2 needs a bounded grid: on a torus the charges sum to zero.)
  const io::Grid bounded{fg.nx, fg.ny, fg.h, false};
  const auto nf =
      synth::director_field(bounded, [&](double x, double y) { return synth::director_angle(put, cst, x, y); });
  const auto defects = analysis::find_defects(nf, analysis::DefectMethod::degenerate);
  ASSERT_EQ(defects.size(), 1u);
  ASSERT_NEAR(std::abs(synth::angle_diff(defects[0].axis, head)), 0, 0.05);

  auto speed = [&](double r) {  // (s' + s / r) rc / 2, 1 at the core
    if (r < 1e-9) return 1.0;
    const double s = std::tanh(r / rc), ds = (1 - s * s) / rc;
    return 0.5 * rc * (ds + s / r);
  };
  double eyy_head[2], exy_head[2];
  for (int sign : {+1, -1}) {  // +1 extensile, -1 contractile
    std::vector<Vec2> c, v;
    for (const auto& s : synth::periodic_hex_sites(40, 40, fg.nx, fg.ny, 0.2, 0.3)) {
      const double x = s[0] * fg.h, y = s[1] * fg.h;
      const Vec2 d = analysis::displacement(p, {x, y}, fg);
      const double u = sign * speed(std::hypot(d[0], d[1]));
      c.push_back({x, y});
      v.push_back({u * std::cos(head), u * std::sin(head)});
    }
    const io::Grid sg = analysis::sampling_grid(fg, 0.5);
    const auto e = analysis::strain_rate(analysis::interpolate_velocity(fg, sg, c, v));
    analysis::StrainAverager avg(8.0, 16);
    EXPECT_EQ(avg.add(e, defects), 1);
    const auto m = avg.result();
    EXPECT_EQ(m.n_defects, 1);
    // On the axis ahead of the core (xi ~ 0, eta in [1, 3]).
    double sum = 0, sxy = 0;
    int n = 0;
    for (int j = 0; j < m.n; ++j)
      for (int i = 0; i < m.n; ++i)
        if (std::abs(m.coord[std::size_t(i)]) < 0.5 && m.coord[std::size_t(j)] > 1 && m.coord[std::size_t(j)] < 3) {
          sum += m.eyy[std::size_t(j) * m.n + i];
          sxy += m.exy[std::size_t(j) * m.n + i];
          ++n;
        }
    ASSERT_GT(n, 0);
    eyy_head[sign > 0 ? 0 : 1] = sum / n;
    exy_head[sign > 0 ? 0 : 1] = sxy / n;
  }
  // d/deta of speed(eta) at eta = 2 is about -0.2 (analytic: ~ -0.19).
  EXPECT_LT(eyy_head[0], -0.05);
  EXPECT_GT(eyy_head[1], 0.05);
  EXPECT_NEAR(eyy_head[0], -eyy_head[1], 1e-9);
  // On the axis the flow has no shear in the defect frame (symmetry xi -> -xi).
  EXPECT_NEAR(exy_head[0], 0, 0.02);
}
