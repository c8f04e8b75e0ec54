#include "cellfield/analysis/interaction.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cellfield/io/error.hpp"
#include "roots.hpp"

namespace cellfield::analysis {

double interaction_B(double phi, double eps) {
  const double d = phi * phi - 1.0;
  return 3.0 / (std::sqrt(2.0) * eps) * 0.25 * d * d;
}

double interaction_w(double phi) {
  const double p = std::clamp(phi, -1.0 + 1e-12, 1.0 - 1e-12);
  const double a = std::atanh(p);
  return std::exp(-2.0 * a * a);
}

namespace {

// In u = n / (sqrt 2 eps): B dn = (3/4) sech^4(u) du, and the other cell's
// profile, displaced by gamma = gap / (sqrt 2 eps), has w = exp(-2 (u - gamma)^2).
double flat_integrand(double u, void* params) {
  const double gamma = *static_cast<const double*>(params);
  const double s = 1.0 / std::cosh(u);
  const double s2 = s * s;
  return 0.75 * s2 * s2 * std::exp(-2.0 * (u - gamma) * (u - gamma));
}

}  // namespace

double flat_contact_interaction(double gap_over_eps) {
  double gamma = std::abs(gap_over_eps) / std::sqrt(2.0);
  gsl_function F;
  F.function = &flat_integrand;
  F.params = &gamma;
  gsl_integration_workspace* ws = gsl_integration_workspace_alloc(200);
  const gsl_error_handler_t* old = gsl_set_error_handler_off();
  // The integrand is a product of two bumps at 0 and gamma: integrate piecewise
  // between them and far enough out that both tails are below 1e-30.
  const double pts[4] = {-30.0, 0.0, gamma, gamma + 30.0};
  double total = 0;
  int status = 0;
  for (int k = 0; k < 3; ++k) {
    if (!(pts[k + 1] > pts[k])) continue;
    double r = 0, err = 0;
    status |= gsl_integration_qag(&F, pts[k], pts[k + 1], 1e-15, 1e-12, 200, GSL_INTEG_GAUSS61, ws, &r, &err);
    total += r;
  }
  gsl_set_error_handler(old);
  gsl_integration_workspace_free(ws);
  if (status != 0) throw std::runtime_error("flat_contact_interaction: quadrature did not converge");
  return total;
}

double interaction_range(double fraction) {
  if (!(fraction > 0 && fraction < 1)) throw Error("the interaction fraction must lie strictly between 0 and 1");
  const double c0 = flat_contact_interaction(0.0);
  struct P {
    double c0, f;
  } p{c0, fraction};
  // c(g) falls monotonically for g > 0; at 30 eps it is below 1e-150.
  const double r = detail::brent(
      [](double g, void* v) {
        const P& q = *static_cast<const P*>(v);
        return flat_contact_interaction(g) / q.c0 - q.f;
      },
      &p, 0.0, 30.0);
  return r;
}

namespace {

// Offsets s (patch j's index = patch i's index - s) at which two patches of
// widths wi, wj with (unwrapped) origins oi, oj share points along one axis of
// n points; periodic axes try every image. Each result is the range [lo, hi) of
// patch i's indices.
struct Span {
  int s, lo, hi;
};
void spans(int oi, int wi, int oj, int wj, int n, bool periodic, std::vector<Span>& out) {
  out.clear();
  wi = periodic ? std::min(wi, n) : wi;  // a patch wider than the grid would repeat points
  const int d = oj - oi;
  const int kmax = periodic ? (wi + wj) / n + 2 : 0;
  for (int k = -kmax; k <= kmax; ++k) {
    const int s = d + k * n;
    int lo = std::max(0, s), hi = std::min(wi, s + wj);
    if (!periodic) {  // points of a bounded grid only
      lo = std::max(lo, -oi);
      hi = std::min(hi, n - oi);
    }
    if (lo < hi) out.push_back({s, lo, hi});
  }
}

}  // namespace

std::vector<PairInteraction> pair_interactions(const io::Frame& frame, double eps) {
  const io::Grid& g = frame.grid;
  const int n = int(frame.cells.size());
  std::vector<std::vector<double>> B(static_cast<std::size_t>(n)), W(static_cast<std::size_t>(n));
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    const auto& phi = frame.cells[std::size_t(i)].phi;
    auto& b = B[std::size_t(i)];
    auto& w = W[std::size_t(i)];
    b.resize(phi.size());
    w.resize(phi.size());
    for (std::size_t k = 0; k < phi.size(); ++k) {
      b[k] = interaction_B(phi[k], eps);
      w[k] = interaction_w(phi[k]);
    }
  }
  std::vector<PairInteraction> pairs;
  std::vector<Span> sx, sy;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const auto& pi = frame.cells[std::size_t(i)].patch;
      const auto& pj = frame.cells[std::size_t(j)].patch;
      spans(pi.ox, pi.w, pj.ox, pj.w, g.nx, g.periodic, sx);
      if (sx.empty()) continue;
      spans(pi.oy, pi.h, pj.oy, pj.h, g.ny, g.periodic, sy);
      if (sy.empty()) continue;
      pairs.push_back({i, j, 0.0});
    }
  const double h2 = g.h * g.h;
#pragma omp parallel for schedule(dynamic, 4)
  for (long p = 0; p < long(pairs.size()); ++p) {
    PairInteraction& pr = pairs[std::size_t(p)];
    const auto& pi = frame.cells[std::size_t(pr.a)].patch;
    const auto& pj = frame.cells[std::size_t(pr.b)].patch;
    std::vector<Span> ax, ay;
    spans(pi.ox, pi.w, pj.ox, pj.w, g.nx, g.periodic, ax);
    spans(pi.oy, pi.h, pj.oy, pj.h, g.ny, g.periodic, ay);
    const auto& Bi = B[std::size_t(pr.a)];
    const auto& Wi = W[std::size_t(pr.a)];
    const auto& Bj = B[std::size_t(pr.b)];
    const auto& Wj = W[std::size_t(pr.b)];
    double sum = 0;
    for (const Span& y : ay)
      for (int bi = y.lo; bi < y.hi; ++bi) {
        const std::size_t ri = std::size_t(bi) * std::size_t(pi.w);
        const std::size_t rj = std::size_t(bi - y.s) * std::size_t(pj.w);
        for (const Span& x : ax)
          for (int ai = x.lo; ai < x.hi; ++ai) {
            const std::size_t ki = ri + std::size_t(ai), kj = rj + std::size_t(ai - x.s);
            sum += Bi[ki] * Wj[kj] + Bj[kj] * Wi[ki];
          }
      }
    pr.value = 0.5 * h2 * sum;
  }
  return pairs;
}

}  // namespace cellfield::analysis
