#pragma once
// Coordination statistics and the k-Gamma shape-variability fit.
#include <map>
#include <string>
#include <vector>

namespace cellfield::analysis {

struct CoordinationStats {
  long n = 0;                  // cells counted
  std::map<int, double> P_q;   // q -> fraction of cells (sums to 1)
  std::map<int, long> counts;  // q -> number of cells
  double mean_q = 0;
  double mu = 0;       // sum_q (q - 6)^2 P(q)
  bool solid = false;  // mu <= kSolidThreshold
};

inline constexpr double kSolidThreshold = 0.001;

// Throws cellfield::Error when q is empty.
CoordinationStats coordination_stats(const std::vector<int>& q);

// x = AR/<AR>  |  x = (AR-1)/(<AR>-1)  |  x = AR^2/<AR^2> (the ratio of the
// second-moment tensor's eigenvalues, AR^2, in place of AR)  |  x = s/<s>, s
// the positive eigenvalue of the traceless shape tensor S_i (docs/analysis.md)
enum class KGammaVariable { ar, atia, eigen, shape };
KGammaVariable parse_kgamma_variable(const std::string& name);  // "ar" | "atia" | "eigen" | "shape"
std::string to_string(KGammaVariable v);
inline constexpr KGammaVariable kKGammaVariables[] = {KGammaVariable::ar, KGammaVariable::atia, KGammaVariable::eigen,
                                                      KGammaVariable::shape};

// The rescaled variable for every cell, from its aspect ratio (`ar`, `atia`,
// `eigen`) or from its shape tensor's positive eigenvalue s (`shape`); NaN
// where it is not positive (AR == 1 under `atia`, s == 0 under `shape`),
// which the fit skips.
std::vector<double> k_gamma_variable(const std::vector<double>& aspect_ratio,
                                     const std::vector<double>& shape_eigenvalue, KGammaVariable v);

struct KGammaFit {
  double k = 0;
  double ci_low = 0, ci_high = 0;  // 95 % profile-likelihood interval
  long n = 0;                      // samples used (finite, > 0)
  double mean_log_x = 0;           // <ln x> after rescaling x to mean one
};

// Log-likelihood of PDF(x, k) = k^k / Gamma(k) x^(k-1) e^(-k x) for samples x
// (already of mean one; no rescaling here).
double k_gamma_log_likelihood(double k, const std::vector<double>& x);

// Maximum-likelihood k. The samples are first divided by their mean (so the
// fit equals the profile of a two-parameter Gamma fit), then k solves
// ln k - psi(k) = -<ln x> (GSL Brent). The interval holds the k whose
// log-likelihood is within chi2_1(0.95)/2 = 1.9207 of the maximum. Throws
// cellfield::Error for fewer than two usable samples or identical samples.
KGammaFit fit_k_gamma(const std::vector<double>& samples);

}  // namespace cellfield::analysis
