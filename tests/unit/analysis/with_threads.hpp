#pragma once
// The thread-count tests of the analyses run the same analysis on 1 and on 2
// OpenMP threads and compare the results bitwise.
#include <omp.h>

namespace cellfield::test {

// fn() on n OpenMP threads; the thread count is restored after.
template <class F>
auto with_threads(int n, F fn) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(n);
  auto r = fn();
  omp_set_num_threads(saved);
  return r;
}

}  // namespace cellfield::test
