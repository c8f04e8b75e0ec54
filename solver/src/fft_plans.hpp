#pragma once
// One real-to-complex and one complex-to-real FFT of an L x L periodic patch, shared by
// the patch solvers (docs/numerics.md). The plans are made once with FFTW_ESTIMATE (the
// same plan, hence the same rounding, on every run) under one lock for the whole solver
// library, since FFTW's planner is not thread-safe; each thread executes them on its own
// FFTW-aligned buffers. Neither transform is normalised. Memory that cannot be had
// throws std::bad_alloc.
#include <fftw3.h>

#include <cstddef>
#include <vector>

namespace cellfield::solver {

class FftPlans {
 public:
  FftPlans(int L, int n_threads);
  ~FftPlans();
  FftPlans(const FftPlans&) = delete;
  FftPlans& operator=(const FftPlans&) = delete;

  std::size_t points() const { return std::size_t(L_) * L_; }
  std::size_t modes() const { return std::size_t(L_) * (L_ / 2 + 1); }  // half spectrum, row (y) major
  double* real(int t) const { return buf_[t].real; }
  fftw_complex* spectrum(int t) const { return buf_[t].spec; }
  void forward(int t) const { fftw_execute_dft_r2c(fwd_, buf_[t].real, buf_[t].spec); }
  void backward(int t) const { fftw_execute_dft_c2r(bwd_, buf_[t].spec, buf_[t].real); }

 private:
  void release();
  int L_;
  fftw_plan fwd_ = nullptr, bwd_ = nullptr;
  struct Buffers {
    double* real = nullptr;
    fftw_complex* spec = nullptr;
  };
  std::vector<Buffers> buf_;
};

}  // namespace cellfield::solver
