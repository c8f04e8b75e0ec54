// Coordination statistics and the k-Gamma maximum-likelihood fit.
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sf_psi.h>
#include <gtest/gtest.h>

#include <cmath>

#include "cellfield/analysis/statistics.hpp"
#include "cellfield/io/error.hpp"

using namespace cellfield;
using namespace cellfield::analysis;

namespace {

std::vector<double> gamma_samples(double k, double scale, int n, unsigned long seed) {
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, seed);
  std::vector<double> x(static_cast<std::size_t>(n));
  for (double& v : x) v = gsl_ran_gamma(r, k, scale);
  gsl_rng_free(r);
  return x;
}

}  // namespace

TEST(Coordination, DistributionMeanAndMu) {
  const auto s = coordination_stats({5, 6, 7, 6, 6, 4});
  EXPECT_EQ(s.n, 6);
  EXPECT_DOUBLE_EQ(s.P_q.at(6), 0.5);
  EXPECT_DOUBLE_EQ(s.P_q.at(4), 1.0 / 6);
  EXPECT_DOUBLE_EQ(s.mean_q, 34.0 / 6);
  EXPECT_DOUBLE_EQ(s.mu, (1 + 1 + 4) / 6.0);
  EXPECT_FALSE(s.solid);
  const auto hex = coordination_stats(std::vector<int>(50, 6));
  EXPECT_EQ(hex.mu, 0.0);
  EXPECT_TRUE(hex.solid);
  EXPECT_THROW(coordination_stats({}), Error);
}

TEST(KGamma, RecoversKnownKWithinTheInterval) {
  // Profile-likelihood intervals at 95 % should cover the true k in about 95 %
  // of independent samples; with 40 fixed seeds, demand at least 34.
  for (double k_true : {1.5, 2.5, 6.0}) {
    int covered = 0;
    for (unsigned long seed = 1; seed <= 40; ++seed) {
      const KGammaFit fit = fit_k_gamma(gamma_samples(k_true, 0.37, 1500, seed));
      EXPECT_LT(fit.ci_low, fit.k);
      EXPECT_GT(fit.ci_high, fit.k);
      covered += fit.ci_low <= k_true && k_true <= fit.ci_high;
    }
    EXPECT_GE(covered, 34) << "k = " << k_true;
  }
}

TEST(KGamma, SolvesTheClosedFormLikelihoodEquation) {
  const std::vector<double> raw = gamma_samples(2.5, 1.0, 800, 7);
  const KGammaFit fit = fit_k_gamma(raw);
  // Recompute <ln x> of the mean-one data here, independently of the fit.
  double mean = 0;
  for (double v : raw) mean += v;
  mean /= double(raw.size());
  double mean_log = 0;
  std::vector<double> x;
  for (double v : raw) {
    x.push_back(v / mean);
    mean_log += std::log(v / mean);
  }
  mean_log /= double(raw.size());
  EXPECT_NEAR(std::log(fit.k) - gsl_sf_psi(fit.k), -mean_log, 1e-10);
  // It is the maximum of the k-Gamma log-likelihood.
  const double l0 = k_gamma_log_likelihood(fit.k, x);
  EXPECT_GT(l0, k_gamma_log_likelihood(fit.k * 1.01, x));
  EXPECT_GT(l0, k_gamma_log_likelihood(fit.k * 0.99, x));
  // The interval ends lie 1.92 log-likelihood units below the maximum ...
  EXPECT_NEAR(l0 - k_gamma_log_likelihood(fit.ci_low, x), 1.920729410347062, 1e-6);
  EXPECT_NEAR(l0 - k_gamma_log_likelihood(fit.ci_high, x), 1.920729410347062, 1e-6);
  // ... and for large n agree with the Fisher-information (Wald) interval,
  // I(k) = psi'(k) - 1/k per sample.
  const double se = 1.0 / std::sqrt(double(x.size()) * (gsl_sf_psi_1(fit.k) - 1.0 / fit.k));
  EXPECT_NEAR(fit.ci_high - fit.ci_low, 2 * 1.959964 * se, 0.05 * 2 * 1.959964 * se);
}

TEST(KGamma, ScaleInvariantAndRefusesDegenerateInput) {
  const auto x = gamma_samples(3.0, 1.0, 300, 11);
  std::vector<double> y;
  for (double v : x) y.push_back(4.2 * v);
  EXPECT_NEAR(fit_k_gamma(x).k, fit_k_gamma(y).k, 1e-9);
  EXPECT_THROW(fit_k_gamma({1.0}), Error);
  EXPECT_THROW(fit_k_gamma({2.0, 2.0, 2.0}), Error);
}

TEST(KGamma, VariablesArAndAtia) {
  const std::vector<double> ar = {1.0, 2.0, 3.0};
  const auto a = k_gamma_variable(ar, {}, KGammaVariable::ar);
  EXPECT_DOUBLE_EQ(a[0], 0.5);
  EXPECT_DOUBLE_EQ(a[2], 1.5);
  const auto t = k_gamma_variable(ar, {}, KGammaVariable::atia);
  EXPECT_TRUE(std::isnan(t[0]));  // AR = 1 maps to x = 0, outside the Gamma support
  EXPECT_DOUBLE_EQ(t[1], 1.0);
  EXPECT_DOUBLE_EQ(t[2], 2.0);
  EXPECT_EQ(parse_kgamma_variable("atia"), KGammaVariable::atia);
  EXPECT_THROW(parse_kgamma_variable("AR"), Error);
  // eigen: AR^2 = 1, 4, 9 over their mean 14/3.
  const auto e = k_gamma_variable(ar, {}, KGammaVariable::eigen);
  EXPECT_DOUBLE_EQ(e[0], 3.0 / 14.0);
  EXPECT_DOUBLE_EQ(e[1], 12.0 / 14.0);
  EXPECT_DOUBLE_EQ(e[2], 27.0 / 14.0);
  EXPECT_EQ(parse_kgamma_variable("eigen"), KGammaVariable::eigen);
  EXPECT_EQ(to_string(KGammaVariable::eigen), "eigen");
  // shape: s over its mean, from the shape tensor's eigenvalues (the aspect
  // ratios are not used); s = 0 maps to x = 0, outside the support.
  const std::vector<double> s = {0.0, 1.0, 5.0};
  const auto sh = k_gamma_variable(ar, s, KGammaVariable::shape);
  EXPECT_TRUE(std::isnan(sh[0]));
  EXPECT_DOUBLE_EQ(sh[1], 0.5);
  EXPECT_DOUBLE_EQ(sh[2], 2.5);
  EXPECT_EQ(parse_kgamma_variable("shape"), KGammaVariable::shape);
  for (KGammaVariable v : kKGammaVariables) EXPECT_EQ(parse_kgamma_variable(to_string(v)), v);
}
