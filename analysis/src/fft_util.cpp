#include "fft_util.hpp"

#include <mutex>

namespace cellfield::analysis::detail {

namespace {
std::mutex& plan_mutex() {
  static std::mutex m;
  return m;
}
}  // namespace

RealFft2d::RealFft2d(int nx, int ny) : nx_(nx), ny_(ny) {
  std::lock_guard<std::mutex> lock(plan_mutex());
  real_ = fftw_alloc_real(std::size_t(nx) * ny);
  spec_ = fftw_alloc_complex(std::size_t(nx / 2 + 1) * ny);
  fwd_ = fftw_plan_dft_r2c_2d(ny, nx, real_, spec_, FFTW_ESTIMATE);
  bwd_ = fftw_plan_dft_c2r_2d(ny, nx, spec_, real_, FFTW_ESTIMATE);
}

RealFft2d::~RealFft2d() {
  std::lock_guard<std::mutex> lock(plan_mutex());
  fftw_destroy_plan(fwd_);
  fftw_destroy_plan(bwd_);
  fftw_free(real_);
  fftw_free(spec_);
}

void RealFft2d::forward() { fftw_execute(fwd_); }
void RealFft2d::backward() { fftw_execute(bwd_); }

int fft_size(int n) {
  for (int m = std::max(n, 1);; ++m) {
    int r = m;
    for (int p : {2, 3, 5})
      while (r % p == 0) r /= p;
    if (r == 1) return m;
  }
}

}  // namespace cellfield::analysis::detail
