#pragma once
// Root bracketing shared by the analysis sources: GSL's Brent solver on [lo, hi]
// (f changes sign there), to an absolute interval width of 1e-13.
#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>

namespace cellfield::analysis::detail {

inline double brent(double (*f)(double, void*), void* params, double lo, double hi) {
  gsl_function F{f, params};
  gsl_root_fsolver* s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
  gsl_root_fsolver_set(s, &F, lo, hi);
  double r = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    gsl_root_fsolver_iterate(s);
    r = gsl_root_fsolver_root(s);
    const double a = gsl_root_fsolver_x_lower(s), b = gsl_root_fsolver_x_upper(s);
    if (gsl_root_test_interval(a, b, 0, 1e-13) == GSL_SUCCESS) break;
  }
  gsl_root_fsolver_free(s);
  return r;
}

}  // namespace cellfield::analysis::detail
