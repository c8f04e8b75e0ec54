#include "cellfield/analysis/correlation.hpp"

#include <cmath>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame.hpp"
#include "fft_util.hpp"

namespace cellfield::analysis {

void RadialCorrelation::add(const std::vector<double>& field, const io::Grid& g) {
  if (std::isnan(dr_)) dr_ = g.h;
  if (!(dr_ > 0)) throw Error("correlation bin width must be positive");
  const int nx = g.periodic ? g.nx : detail::fft_size(2 * g.nx);
  const int ny = g.periodic ? g.ny : detail::fft_size(2 * g.ny);
  detail::RealFft2d fw(nx, ny), fm(nx, ny);
  std::fill(fw.real(), fw.real() + std::size_t(nx) * ny, 0.0);
  std::fill(fm.real(), fm.real() + std::size_t(nx) * ny, 0.0);
  bool any = false;
  for (int y = 0; y < g.ny; ++y)
    for (int x = 0; x < g.nx; ++x) {
      const double v = field[std::size_t(y) * g.nx + x];
      if (!std::isfinite(v)) continue;
      fw.real()[std::size_t(y) * nx + x] = v;
      fm.real()[std::size_t(y) * nx + x] = 1;
      any = true;
    }
  if (!any) return;
  fw.forward();
  fm.forward();
  const std::size_t ns = std::size_t(fw.nkx()) * ny;
  for (std::size_t k = 0; k < ns; ++k) {
    fw.spectrum()[k] = std::norm(fw.spectrum()[k]);
    fm.spectrum()[k] = std::norm(fm.spectrum()[k]);
  }
  fw.backward();
  fm.backward();
  const double norm = 1.0 / (double(nx) * ny);
  const double rmax = 0.5 * std::min(g.lx(), g.ly());
  const int nb = int(std::floor(rmax / dr_ + 1e-9)) + 1;
  if (int(sum_.size()) < nb) {
    sum_.resize(std::size_t(nb), 0.0);
    count_.resize(std::size_t(nb), 0.0);
  }
  // The lag maps are circular in FFT index space (periodic: the box; padded:
  // lags -(n-1)..(n-1)). Bilinear value at a lag (dx, dy) in grid points.
  const double* num = fw.real();
  const double* cnt = fm.real();
  auto lerp = [&](const double* m, double dx, double dy) {
    const int i0 = int(std::floor(dx)), j0 = int(std::floor(dy));
    const double fx = dx - i0, fy = dy - j0;
    auto at = [&](int i, int j) {
      return m[std::size_t(io::wrap_index(j, ny)) * nx + std::size_t(io::wrap_index(i, nx))];
    };
    return (1 - fy) * ((1 - fx) * at(i0, j0) + fx * at(i0 + 1, j0)) +
           fy * ((1 - fx) * at(i0, j0 + 1) + fx * at(i0 + 1, j0 + 1));
  };
  // Angular average on the circle |r| = k dr (uniform in angle, so the square
  // lattice of lags does not weight some directions more than others).
  for (int k = 0; k < nb; ++k) {
    const double rk = k * dr_ / g.h;  // grid points
    const int m = k == 0 ? 1 : std::max(16, int(std::ceil(4 * M_PI * rk)));
    double s = 0, c = 0;
    for (int a = 0; a < m; ++a) {
      const double phi = 2 * M_PI * (a + 0.5) / m;
      s += lerp(num, rk * std::cos(phi), rk * std::sin(phi));
      c += lerp(cnt, rk * std::cos(phi), rk * std::sin(phi));
    }
    // Sums of products and pair counts (up to the common factor 1 / m).
    if (c * norm / m >= 0.5) {
      sum_[std::size_t(k)] += s * norm / m;
      count_[std::size_t(k)] += c * norm / m;
    }
  }
  ++n_;
}

std::vector<double> RadialCorrelation::r() const {
  std::vector<double> out(sum_.size());
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = double(k) * dr_;
  return out;
}

std::vector<double> RadialCorrelation::normalised() const {
  std::vector<double> out(sum_.size(), io::kNaN);
  if (sum_.empty() || count_[0] <= 0) return out;
  const double c0 = sum_[0] / count_[0];
  for (std::size_t k = 0; k < out.size(); ++k)
    if (count_[k] > 0 && c0 != 0) out[k] = sum_[k] / count_[k] / c0;
  return out;
}

double first_minimum(const std::vector<double>& r, const std::vector<double>& c) {
  for (std::size_t k = 1; k + 1 < c.size(); ++k) {
    if (!std::isfinite(c[k - 1]) || !std::isfinite(c[k]) || !std::isfinite(c[k + 1])) continue;
    if (c[k - 1] > c[k] && c[k] <= c[k + 1]) {
      const double den = c[k - 1] - 2 * c[k] + c[k + 1];
      const double dr = r[k + 1] - r[k];
      const double off = den > 0 ? 0.5 * (c[k - 1] - c[k + 1]) / den : 0.0;
      return r[k] + off * dr;
    }
  }
  return io::kNaN;
}

}  // namespace cellfield::analysis
