#include "fft_plans.hpp"

#include <algorithm>
#include <mutex>
#include <new>

namespace cellfield::solver {

namespace {
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}
}  // namespace

FftPlans::FftPlans(int L, int n_threads) : L_(L) {
  buf_.resize(std::max(1, n_threads));
  bool allocated = true;
  for (auto& b : buf_) {
    b.real = fftw_alloc_real(points());
    b.spec = fftw_alloc_complex(modes());
    allocated = allocated && b.real && b.spec;
  }
  if (allocated) {
    std::lock_guard<std::mutex> lock(planner_mutex());
    fwd_ = fftw_plan_dft_r2c_2d(L, L, buf_[0].real, buf_[0].spec, FFTW_ESTIMATE);
    bwd_ = fftw_plan_dft_c2r_2d(L, L, buf_[0].spec, buf_[0].real, FFTW_ESTIMATE);
  }
  if (!allocated || !fwd_ || !bwd_) {  // (the destructor does not run for a constructor that throws)
    release();
    throw std::bad_alloc();
  }
}

FftPlans::~FftPlans() { release(); }

void FftPlans::release() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  if (fwd_) fftw_destroy_plan(fwd_);
  if (bwd_) fftw_destroy_plan(bwd_);
  for (auto& b : buf_) {
    fftw_free(b.real);  // (null is allowed)
    fftw_free(b.spec);
  }
  fwd_ = bwd_ = nullptr;
  buf_.clear();
}

}  // namespace cellfield::solver
