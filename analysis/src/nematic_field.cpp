#include "cellfield/analysis/nematic_field.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "cellfield/io/error.hpp"
#include "choice.hpp"
#include "fft_util.hpp"

namespace cellfield::analysis {

CellTensor parse_cell_tensor(const std::string& name) {
  return detail::parse_choice<CellTensor>(
      name, "cell tensor",
      {{"shape", CellTensor::shape}, {"moment", CellTensor::moment}, {"auto", CellTensor::automatic}});
}

double NematicField::director(int ix, int iy) const {
  const std::size_t k = std::size_t(iy) * grid.nx + ix;
  double a = 0.5 * std::atan2(s12[k], s11[k]);
  if (a <= -M_PI / 2) a += M_PI;
  return a;
}

double mean_cell_radius(const std::vector<CellShape>& shapes) {
  if (shapes.empty()) return 0;
  double a = 0;
  for (const CellShape& s : shapes) a += s.geometry.area;
  return std::sqrt(a / double(shapes.size()) / M_PI);
}

void gaussian_smooth(std::vector<std::vector<double>*> fields, const io::Grid& g, double sigma) {
  if (fields.empty() || !(sigma > 0)) return;
  const double sp = sigma / g.h;  // grid points
  const int pad = g.periodic ? 0 : int(std::ceil(4 * sp));
  const int nx = g.periodic ? g.nx : detail::fft_size(g.nx + pad);
  const int ny = g.periodic ? g.ny : detail::fft_size(g.ny + pad);
  detail::RealFft2d fft(nx, ny);
  const int nkx = fft.nkx();
  // exp(-sigma^2 k^2 / 2), k = 2 pi m / n per grid point.
  std::vector<double> gx(static_cast<std::size_t>(nkx) + 0), gy(static_cast<std::size_t>(ny) + 0);
  for (int m = 0; m < nkx; ++m) {
    const double k = 2 * M_PI * m / nx;
    gx[std::size_t(m)] = std::exp(-0.5 * sp * sp * k * k);
  }
  for (int m = 0; m < ny; ++m) {
    const int mm = m <= ny / 2 ? m : m - ny;
    const double k = 2 * M_PI * mm / ny;
    gy[std::size_t(m)] = std::exp(-0.5 * sp * sp * k * k);
  }
  const double norm = 1.0 / (double(nx) * ny);
  for (std::vector<double>* f : fields) {
    double* r = fft.real();
    std::fill(r, r + std::size_t(nx) * ny, 0.0);
    for (int y = 0; y < g.ny; ++y) std::copy_n(f->data() + std::size_t(y) * g.nx, g.nx, r + std::size_t(y) * nx);
    fft.forward();
    std::complex<double>* s = fft.spectrum();
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nkx; ++x) s[std::size_t(y) * nkx + x] *= gx[x] * gy[y] * norm;
    fft.backward();
    for (int y = 0; y < g.ny; ++y) std::copy_n(r + std::size_t(y) * nx, g.nx, f->data() + std::size_t(y) * g.nx);
  }
}

double sample_bilinear(const std::vector<double>& f, const io::Grid& g, double x, double y) {
  const double u = x / g.h, v = y / g.h;
  int i0 = int(std::floor(u)), j0 = int(std::floor(v));
  const double fu = u - i0, fv = v - j0;
  int i1 = i0 + 1, j1 = j0 + 1;
  if (g.periodic) {
    i0 = io::wrap_index(i0, g.nx), i1 = io::wrap_index(i1, g.nx);
    j0 = io::wrap_index(j0, g.ny), j1 = io::wrap_index(j1, g.ny);
  } else {
    if (i0 < 0 || j0 < 0 || i0 >= g.nx || j0 >= g.ny) return io::kNaN;
    if (i1 >= g.nx) {
      if (fu > 1e-12) return io::kNaN;
      i1 = i0;
    }
    if (j1 >= g.ny) {
      if (fv > 1e-12) return io::kNaN;
      j1 = j0;
    }
  }
  auto at = [&](int i, int j) { return f[std::size_t(j) * g.nx + i]; };
  return (1 - fv) * ((1 - fu) * at(i0, j0) + fu * at(i1, j0)) + fv * ((1 - fu) * at(i0, j1) + fu * at(i1, j1));
}

void check_coarse_length(double length, const io::Grid& g, bool is_image) {
  if (!std::isfinite(length)) throw Error(fmt::format("--coarse-length must be a finite number, got {}", length));
  if (length < 0) throw Error(fmt::format("--coarse-length must not be negative, got {}", length));
  const double extent = std::max(g.lx(), g.ly());
  if (length > extent)
    throw Error(
        fmt::format("--coarse-length {} is larger than the {} x {} domain: the "
                    "coarse-grained field would be one average",
                    length, g.lx(), g.ly()));
  if (is_image && length < g.h)
    throw Error(
        fmt::format("--coarse-length {} is below one pixel ({}): label cells give a piecewise-constant "
                    "tensor with gaps between cells, and without smoothing every junction and gap makes "
                    "spurious defects; use about a cell radius (the default, when the option is left out)",
                    length, g.h));
}

NematicField nematic_field(const io::Frame& frame, const std::vector<CellShape>& shapes, const NematicOptions& opts,
                           bool is_image) {
  const io::Grid& g = frame.grid;
  if (shapes.size() != frame.cells.size())
    throw Error("nematic_field: one shape per cell expected", ExitCode::internal);
  NematicField nf;
  nf.grid = g;
  const std::size_t n = std::size_t(g.size());
  nf.s11.assign(n, 0.0);
  nf.s12.assign(n, 0.0);
  nf.coverage.assign(n, 0.0);
  nf.mean_cell_radius = mean_cell_radius(shapes);
  nf.coarse_length = std::isnan(opts.coarse_length) ? nf.mean_cell_radius : opts.coarse_length;
  check_coarse_length(nf.coarse_length, g, is_image);
  if (!(opts.min_coverage > 0 && opts.min_coverage <= 1))
    throw Error(fmt::format("--min-coverage must be in (0, 1], got {}", opts.min_coverage));
  const bool use_moment = opts.tensor == CellTensor::moment || (opts.tensor == CellTensor::automatic && is_image);

  for (std::size_t c = 0; c < frame.cells.size(); ++c) {
    const io::CellRecord& cell = frame.cells[c];
    const CellGeometry& geo = shapes[c].geometry;
    double t11, t12;
    if (use_moment) {
      const double tr = 0.5 * (geo.moment[0] + geo.moment[2]);
      t11 = tr > 0 ? 0.5 * (geo.moment[0] - geo.moment[2]) / tr : 0.0;
      t12 = tr > 0 ? geo.moment[1] / tr : 0.0;
    } else {
      t11 = geo.shape[0];
      t12 = geo.shape[1];
    }
    const io::CellWeight weight = io::cell_weight(cell);
    for (int b = 0; b < cell.patch.h; ++b)
      for (int a = 0; a < cell.patch.w; ++a) {
        const double wt = weight(cell.at(a, b));
        if (wt <= 0 || !cell.patch.inside(a, b, g)) continue;
        const std::size_t k = cell.patch.global_index(a, b, g);
        nf.s11[k] += t11 * wt;
        nf.s12[k] += t12 * wt;
        nf.coverage[k] += wt;
      }
  }
  // The domain: the allowed points, or the whole grid.
  std::vector<double> domain(n, 1.0);
  if (!frame.allowed.empty())
    for (std::size_t k = 0; k < n; ++k) domain[k] = frame.allowed[k] ? 1.0 : 0.0;
  double covered = 0, dom = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (domain[k] > 0) covered += nf.coverage[k], dom += 1;
  nf.covered_fraction = dom > 0 ? covered / dom : 0.0;

  const bool smooth = nf.coarse_length > 0;
  if (smooth) {
    // Normalised convolution: dividing by the smoothed coverage makes S the
    // local mean tensor of the cells however sparse they are, and dividing the
    // coverage by the smoothed domain makes it the covered fraction of the
    // domain near the point, also at the image edge and next to walls.
    const bool whole = frame.allowed.empty() && g.periodic;
    if (whole)
      gaussian_smooth({&nf.s11, &nf.s12, &nf.coverage}, g, nf.coarse_length);
    else
      gaussian_smooth({&nf.s11, &nf.s12, &nf.coverage, &domain}, g, nf.coarse_length);
    // FFT round-off leaves values of order 1e-16 far from every cell: below
    // this the point has no cell near it.
    constexpr double kTiny = 1e-9;
    for (std::size_t k = 0; k < n; ++k) {
      const double c = nf.coverage[k];
      if (c > kTiny) {
        nf.s11[k] /= c;
        nf.s12[k] /= c;
      } else {
        nf.s11[k] = nf.s12[k] = 0;
      }
      const double d = whole ? 1.0 : domain[k];
      nf.coverage[k] = d > kTiny ? std::max(0.0, c) / d : 0.0;
    }
  }
  nf.valid.assign(n, 1);
  long n_valid = 0, n_domain = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const bool in_domain = frame.allowed.empty() || frame.allowed[k];
    if (!in_domain) nf.valid[k] = 0;
    if (smooth && !(nf.coverage[k] >= opts.min_coverage)) nf.valid[k] = 0;
    n_domain += in_domain;
    n_valid += nf.valid[k];
  }
  nf.valid_fraction = n_domain > 0 ? double(n_valid) / double(n_domain) : 0.0;
  return nf;
}

}  // namespace cellfield::analysis
