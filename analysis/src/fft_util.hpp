#pragma once
// Small FFTW wrapper for the analysis (private). Plan creation is not
// thread-safe in FFTW, so it is serialised; execution is.
#include <fftw3.h>

#include <complex>
#include <vector>

namespace cellfield::analysis::detail {

// Real 2-D field of ny rows of nx values <-> its half spectrum ny x (nx/2+1).
class RealFft2d {
 public:
  RealFft2d(int nx, int ny);
  ~RealFft2d();
  RealFft2d(const RealFft2d&) = delete;
  RealFft2d& operator=(const RealFft2d&) = delete;

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int nkx() const { return nx_ / 2 + 1; }
  double* real() { return real_; }
  std::complex<double>* spectrum() { return reinterpret_cast<std::complex<double>*>(spec_); }
  void forward();   // real -> spectrum
  void backward();  // spectrum -> real, unnormalised (multiply by 1/(nx ny))

 private:
  int nx_, ny_;
  double* real_ = nullptr;
  fftw_complex* spec_ = nullptr;
  fftw_plan fwd_ = nullptr, bwd_ = nullptr;
};

// Smallest n' >= n whose prime factors are 2, 3 and 5.
int fft_size(int n);

}  // namespace cellfield::analysis::detail
