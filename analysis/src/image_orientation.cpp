#include "cellfield/analysis/image_orientation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "cellfield/io/error.hpp"
#include "choice.hpp"

namespace cellfield::analysis {

namespace {

// FFT round-off leaves values of order 1e-16 where the Gaussian has no support;
// below this fraction of the mean a weight is none.
constexpr double kTiny = 1e-9;

// Normalised convolution on a bounded grid: G*f / G*(domain) for every field;
// periodic grids need no normalisation.
void smooth_normalised(std::vector<std::vector<double>*> fields, const io::Grid& g, double sigma) {
  if (!(sigma > 0) || fields.empty()) return;
  if (g.periodic) {
    gaussian_smooth(fields, g, sigma);
    return;
  }
  std::vector<double> domain(std::size_t(g.size()), 1.0);
  fields.push_back(&domain);
  gaussian_smooth(fields, g, sigma);
  fields.pop_back();
  for (std::vector<double>* f : fields)
    for (std::size_t k = 0; k < domain.size(); ++k) (*f)[k] /= domain[k];
}

io::Grid image_grid(int nx, int ny, double h) {
  io::Grid g;
  g.nx = nx;
  g.ny = ny;
  g.h = h;
  g.periodic = false;
  return g;
}

void check_length(double v, const char* option, const io::Grid& g) {
  if (!std::isfinite(v)) throw Error(fmt::format("{} must be a finite number, got {}", option, v));
  if (v < 0) throw Error(fmt::format("{} must not be negative, got {}", option, v));
  const double extent = std::max(g.lx(), g.ly());
  if (v > extent)
    throw Error(
        fmt::format("{} {} is larger than the {} x {} image: the smoothed field would be "
                    "one average",
                    option, v, g.lx(), g.ly()));
}

}  // namespace

OrientationMethod parse_orientation(const std::string& name) {
  return detail::parse_choice<OrientationMethod>(name, "orientation",
                                                 {{"cell-shape", OrientationMethod::cell_shape},
                                                  {"structure-tensor", OrientationMethod::structure_tensor},
                                                  {"angle-map", OrientationMethod::angle_map}});
}

std::string orientation_name(OrientationMethod m) {
  switch (m) {
    case OrientationMethod::structure_tensor:
      return "structure-tensor";
    case OrientationMethod::angle_map:
      return "angle-map";
    default:
      return "cell-shape";
  }
}

AngleUnit parse_angle_unit(const std::string& name) {
  return detail::parse_choice<AngleUnit>(name, "angle unit",
                                         {{"rad", AngleUnit::radians}, {"deg", AngleUnit::degrees}});
}

AngleDirection parse_angle_direction(const std::string& name) {
  return detail::parse_choice<AngleDirection>(
      name, "angle direction", {{"ccw", AngleDirection::counterclockwise}, {"cw", AngleDirection::clockwise}});
}

ImageOrientationOptions resolve(const ImageOrientationOptions& o, double h, int nx, int ny) {
  ImageOrientationOptions r = o;
  const io::Grid g = image_grid(nx, ny, h);
  if (std::isnan(r.sigma)) r.sigma = kDefaultSigmaPixels * h;
  if (std::isnan(r.gradient_sigma)) r.gradient_sigma = kDefaultGradientSigmaPixels * h;
  check_length(r.sigma, "--sigma", g);
  check_length(r.gradient_sigma, "--gradient-sigma", g);
  if (r.method == OrientationMethod::structure_tensor && !(r.sigma > 0))
    throw Error(
        "--sigma must be positive for the structure tensor: without integration the tensor of "
        "a single gradient is always fully coherent (coherence 1), and its zeros are only the "
        "points of zero gradient");
  if (!(r.min_weight >= 0 && r.min_weight < 1))
    throw Error(fmt::format("--min-weight must be in [0, 1), got {}", r.min_weight));
  if (r.method == OrientationMethod::angle_map) {
    if (r.angle_unit == AngleUnit::unset)
      throw Error("--orientation angle-map needs --angle-unit rad or deg (the unit of the angle image)");
    if (r.angle_direction == AngleDirection::unset)
      throw Error(
          "--orientation angle-map needs --angle-direction ccw or cw: the way the angles turn on "
          "screen (row 0 at the top); ccw is the usual convention of image-analysis and "
          "polarisation software (check yours on an image of known orientation), cw that "
          "of cellfield's own director.csv. A wrong direction flips every defect's charge");
  }
  return r;
}

StructureTensor structure_tensor(const io::GreyImage& image, double h, double gradient_sigma, double sigma,
                                 const std::string& where) {
  const int nx = image.nx, ny = image.ny;
  if (nx < 2 || ny < 2)
    throw InputError(fmt::format("{}: {}x{} pixels; the structure tensor needs at least 2x2", where, nx, ny));
  StructureTensor st;
  st.grid = image_grid(nx, ny, h);
  const std::size_t n = std::size_t(nx) * std::size_t(ny);
  std::vector<double> img(image.values.begin(), image.values.end());
  for (std::size_t k = 0; k < n; ++k)
    if (!std::isfinite(img[k]))
      throw InputError(
          fmt::format("{}: pixel value {} at row {}, column {} is not a finite number (a grey-level image "
                      "must be finite everywhere; crop or fill masked regions)",
                      where, img[k], k / std::size_t(nx), k % std::size_t(nx)));
  double imax = 0;
  for (double v : img) imax = std::max(imax, std::abs(v));
  st.floor = (1e-12 * imax / h) * (1e-12 * imax / h);
  smooth_normalised({&img}, st.grid, gradient_sigma);
  st.jxx.assign(n, 0.0);
  st.jxy.assign(n, 0.0);
  st.jyy.assign(n, 0.0);
  auto at = [&](int x, int y) { return img[std::size_t(y) * nx + x]; };
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      // Central differences; one-sided at the edges.
      const int x0 = std::max(0, x - 1), x1 = std::min(nx - 1, x + 1);
      const int y0 = std::max(0, y - 1), y1 = std::min(ny - 1, y + 1);
      const double gx = (at(x1, y) - at(x0, y)) / ((x1 - x0) * h);
      const double gy = (at(x, y1) - at(x, y0)) / ((y1 - y0) * h);
      const std::size_t k = std::size_t(y) * nx + x;
      st.jxx[k] = gx * gx;
      st.jxy[k] = gx * gy;
      st.jyy[k] = gy * gy;
    }
  smooth_normalised({&st.jxx, &st.jxy, &st.jyy}, st.grid, sigma);
  return st;
}

NematicField structure_tensor_field(const StructureTensor& j, double sigma, double min_weight) {
  NematicField nf;
  nf.grid = j.grid;
  const std::size_t n = j.jxx.size();
  nf.s11.assign(n, 0.0);
  nf.s12.assign(n, 0.0);
  nf.coverage.assign(n, 0.0);
  nf.valid.assign(n, 0);
  nf.coarse_length = sigma;
  nf.covered_fraction = 1.0;
  double mean = 0;
  for (std::size_t k = 0; k < n; ++k) mean += std::max(0.0, j.jxx[k] + j.jyy[k]);
  mean /= double(n);
  long n_valid = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double tr = j.jxx[k] + j.jyy[k];
    // A uniform region has no orientation.
    if (!(mean > j.floor) || !(tr > kTiny * mean) || !(tr > j.floor)) continue;
    // The director is perpendicular to the mean gradient: the traceless part
    // of J rotated by 90 degrees, i.e. negated.
    nf.s11[k] = (j.jyy[k] - j.jxx[k]) / tr;
    nf.s12[k] = -2 * j.jxy[k] / tr;
    nf.coverage[k] = tr / mean;
    nf.valid[k] = nf.coverage[k] >= min_weight;
    n_valid += nf.valid[k];
  }
  nf.valid_fraction = double(n_valid) / double(n);
  return nf;
}

NematicField angle_map_field(const io::GreyImage& angle, const io::GreyImage* weight, double h,
                             const ImageOrientationOptions& opts, const std::string& where,
                             const std::string& weight_where) {
  const int nx = angle.nx, ny = angle.ny;
  if (nx < 2 || ny < 2)
    throw InputError(fmt::format("{}: {}x{} pixels; an angle map needs at least 2x2", where, nx, ny));
  if (weight && (weight->nx != nx || weight->ny != ny))
    throw InputError(fmt::format("{} is {}x{} pixels but the angle map {} is {}x{}", weight_where, weight->nx,
                                 weight->ny, where, nx, ny));
  if (opts.angle_unit == AngleUnit::unset || opts.angle_direction == AngleDirection::unset)
    throw Error("angle_map_field: angle unit and direction must be set", ExitCode::internal);
  const bool deg = opts.angle_unit == AngleUnit::degrees;
  const double limit = deg ? 360.0 : 2 * M_PI;
  const double to_rad = deg ? M_PI / 180 : 1.0;
  const double sign = opts.angle_direction == AngleDirection::counterclockwise ? -1.0 : 1.0;
  NematicField nf;
  nf.grid = image_grid(nx, ny, h);
  const std::size_t n = std::size_t(nx) * std::size_t(ny);
  nf.s11.assign(n, 0.0);
  nf.s12.assign(n, 0.0);
  std::vector<double> w(n, 1.0);
  double wsum = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double a = angle.values[k];
    if (weight) {
      const double v = weight->values[k];
      if (!std::isfinite(v) || v < 0)
        throw InputError(fmt::format("{}: weight {} at row {}, column {} is not a finite non-negative number",
                                     weight_where, v, k / std::size_t(nx), k % std::size_t(nx)));
      w[k] = v;
    }
    if (std::isnan(a)) {
      w[k] = 0;  // no measurement
      continue;
    }
    if (!(std::abs(a) <= limit * (1 + 1e-12)))
      throw InputError(fmt::format("{}: angle {} at row {}, column {} is outside [-{}, {}] {}{}", where, a,
                                   k / std::size_t(nx), k % std::size_t(nx), deg ? "360" : "2 pi", deg ? "360" : "2 pi",
                                   deg ? "degrees" : "radians",
                                   deg ? "" : "; is the map in degrees? (--angle-unit deg)"));
    const double t = sign * a * to_rad;
    nf.s11[k] = w[k] * std::cos(2 * t);
    nf.s12[k] = w[k] * std::sin(2 * t);
    wsum += w[k];
  }
  if (!(wsum > 0))
    throw InputError(fmt::format("{}: no pixel has a finite angle with a positive weight; nothing to analyse", where));
  const double wmean = wsum / double(n);
  std::vector<double> ws = w;
  nf.coarse_length = opts.sigma;
  smooth_normalised({&nf.s11, &nf.s12, &ws}, nf.grid, opts.sigma);
  nf.coverage.assign(n, 0.0);
  nf.valid.assign(n, 0);
  nf.covered_fraction = 1.0;
  long n_valid = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (ws[k] > kTiny * wmean) {
      nf.s11[k] /= ws[k];
      nf.s12[k] /= ws[k];
      nf.coverage[k] = ws[k] / wmean;
    } else {
      nf.s11[k] = nf.s12[k] = 0;
    }
    nf.valid[k] = ws[k] > kTiny * wmean && nf.coverage[k] >= opts.min_weight;
    n_valid += nf.valid[k];
  }
  nf.valid_fraction = double(n_valid) / double(n);
  return nf;
}

}  // namespace cellfield::analysis
