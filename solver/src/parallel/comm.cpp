// The serial communicator, the choice of communicator and the exact sums.
#include <cmath>
#include <cstdlib>
#include <limits>

#include "cellfield/io/error.hpp"
#include "cellfield/solver/comm.hpp"

namespace cellfield::solver {

void SerialComm::exchange(std::vector<Message>& out, std::vector<Message>& in) const {
  if (!out.empty() || !in.empty())
    throw Error("internal: a serial run has no neighbours to exchange with", ExitCode::internal);
}

void SerialComm::abort(int code) const { std::_Exit(code); }

std::shared_ptr<const Comm> serial_comm() {
  static const std::shared_ptr<const Comm> c = std::make_shared<SerialComm>();
  return c;
}

#ifndef CELLFIELD_HAVE_MPI
std::shared_ptr<const Comm> world_comm() { return serial_comm(); }
bool init_parallel(int*, char***) { return false; }
void finalize_parallel() {}
bool have_mpi() { return false; }
#endif

std::vector<double> exact_sums(const Comm& comm, const double* values, int n_local, int k, long n_total) {
  // The largest magnitude of each entry over all cells; a last slot flags a
  // non-finite value anywhere.
  std::vector<double> mx(std::size_t(k) + 1, 0.0);
  for (int c = 0; c < n_local; ++c)
    for (int e = 0; e < k; ++e) {
      const double v = values[std::size_t(c) * k + e];
      if (!std::isfinite(v))
        mx[k] = 1.0;
      else
        mx[e] = std::max(mx[e], std::abs(v));
    }
  comm.max(mx.data(), k + 1);
  std::vector<double> out(k, 0.0);
  if (mx[k] > 0) {
    out.assign(k, std::numeric_limits<double>::quiet_NaN());
    return out;
  }
  // Entry e in units of 2^-s[e]: every cell's value below 2^(62 - b) in
  // magnitude, b = bits of n_total, so that the sum of all fits in 63 bits.
  int b = 1;
  while ((1L << b) < std::max(1L, n_total)) ++b;
  std::vector<int> s(k, 0);
  for (int e = 0; e < k; ++e) s[e] = mx[e] > 0 ? 62 - b - (std::ilogb(mx[e]) + 1) : 0;
  std::vector<std::int64_t> acc(k, 0);
  for (int c = 0; c < n_local; ++c)
    for (int e = 0; e < k; ++e) acc[e] += std::int64_t(std::llrint(std::ldexp(values[std::size_t(c) * k + e], s[e])));
  comm.sum(acc.data(), k);
  for (int e = 0; e < k; ++e) out[e] = std::ldexp(double(acc[e]), -s[e]);
  return out;
}

}  // namespace cellfield::solver

namespace cellfield::solver {
namespace {
bool g_agreed = false;
}
void mark_agreed() { g_agreed = true; }
bool error_agreed() { return g_agreed; }
}  // namespace cellfield::solver
