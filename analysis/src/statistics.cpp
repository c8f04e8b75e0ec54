#include "cellfield/analysis/statistics.hpp"

#include <fmt/format.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_sf_gamma.h>
#include <gsl/gsl_sf_psi.h>

#include <cmath>
#include <limits>

#include "cellfield/io/error.hpp"
#include "choice.hpp"
#include "roots.hpp"

namespace cellfield::analysis {

CoordinationStats coordination_stats(const std::vector<int>& q) {
  if (q.empty()) throw Error("coordination statistics need at least one cell", ExitCode::input);
  CoordinationStats s;
  s.n = long(q.size());
  double sum = 0;
  for (int v : q) {
    ++s.counts[v];
    sum += v;
  }
  s.mean_q = sum / double(s.n);
  for (const auto& [k, c] : s.counts) {
    const double p = double(c) / double(s.n);
    s.P_q[k] = p;
    s.mu += (k - 6.0) * (k - 6.0) * p;
  }
  s.solid = s.mu <= kSolidThreshold;
  return s;
}

KGammaVariable parse_kgamma_variable(const std::string& name) {
  return detail::parse_choice<KGammaVariable>(name, "k-Gamma variable",
                                              {{"ar", KGammaVariable::ar},
                                               {"atia", KGammaVariable::atia},
                                               {"eigen", KGammaVariable::eigen},
                                               {"shape", KGammaVariable::shape}});
}

std::string to_string(KGammaVariable v) {
  switch (v) {
    case KGammaVariable::ar:
      return "ar";
    case KGammaVariable::atia:
      return "atia";
    case KGammaVariable::eigen:
      return "eigen";
    case KGammaVariable::shape:
      return "shape";
  }
  return "?";
}

std::vector<double> k_gamma_variable(const std::vector<double>& ar, const std::vector<double>& s, KGammaVariable v) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double>& in = v == KGammaVariable::shape ? s : ar;
  // eigen: the ratio of M's eigenvalues, AR^2, in place of AR.
  auto value = [v](double a) { return v == KGammaVariable::eigen ? a * a : a; };
  double mean = 0;
  long n = 0;
  for (double a : in)
    if (std::isfinite(a)) mean += value(a), ++n;
  std::vector<double> x(in.size(), nan);
  if (n == 0) return x;
  mean /= double(n);
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (!std::isfinite(in[i])) continue;
    const double val = v == KGammaVariable::atia ? (in[i] - 1) / (mean - 1) : value(in[i]) / mean;
    if (val > 0 && std::isfinite(val)) x[i] = val;
  }
  return x;
}

double k_gamma_log_likelihood(double k, const std::vector<double>& x) {
  double ll = 0;
  const double c = k * std::log(k) - gsl_sf_lngamma(k);
  for (double v : x) ll += c + (k - 1) * std::log(v) - k * v;
  return ll;
}

namespace {

struct Profile {
  double n, mean_log;
  // Per-sample log-likelihood at shape k for mean-one data: only <ln x> and <x> = 1 enter.
  double ll(double k) const { return n * (k * std::log(k) - gsl_sf_lngamma(k) + (k - 1) * mean_log - k); }
};

using detail::brent;

double score(double k, void* p) {  // ln k - psi(k) + <ln x>
  return std::log(k) - gsl_sf_psi(k) + static_cast<Profile*>(p)->mean_log;
}

struct CiParams {
  Profile prof;
  double target;
};
double ci_eq(double k, void* p) {
  auto* c = static_cast<CiParams*>(p);
  return c->prof.ll(k) - c->target;
}

}  // namespace

KGammaFit fit_k_gamma(const std::vector<double>& samples) {
  std::vector<double> x;
  for (double v : samples)
    if (std::isfinite(v) && v > 0) x.push_back(v);
  if (x.size() < 2)
    throw Error(fmt::format("k-Gamma fit needs at least two positive samples (got {})", x.size()), ExitCode::input);
  double mean = 0;
  for (double v : x) mean += v;
  mean /= double(x.size());
  double mean_log = 0;
  for (double& v : x) {
    v /= mean;
    mean_log += std::log(v);
  }
  mean_log /= double(x.size());
  // By Jensen <ln x> <= ln <x> = 0, with equality only for identical samples.
  if (!(mean_log < -1e-14)) throw Error("k-Gamma fit: all samples are equal (no shape variability)", ExitCode::input);
  gsl_set_error_handler_off();
  Profile prof{double(x.size()), mean_log};
  // ln k - psi(k) decreases from +inf to 0: bracket the root.
  double lo = 1e-6, hi = 1.0;
  while (score(hi, &prof) > 0 && hi < 1e12) hi *= 4;
  const double k = brent(score, &prof, lo, hi);
  KGammaFit fit;
  fit.k = k;
  fit.n = long(x.size());
  fit.mean_log_x = mean_log;
  CiParams cp{prof, prof.ll(k) - 1.920729410347062};  // chi2_1(0.95) / 2
  double a = k;
  while (ci_eq(a, &cp) > 0 && a > 1e-12) a *= 0.5;
  fit.ci_low = brent(ci_eq, &cp, a, k);
  double b = k;
  while (ci_eq(b, &cp) > 0 && b < 1e12) b *= 2;
  fit.ci_high = brent(ci_eq, &cp, k, b);
  return fit;
}

}  // namespace cellfield::analysis
