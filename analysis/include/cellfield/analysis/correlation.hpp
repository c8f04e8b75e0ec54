#pragma once
// Spatial autocorrelation of a scalar field on a grid (FFTW), radially
// averaged: C(r) = <w(x + r) w(x)> over all pairs of valid points (NaN points
// are left out; bounded grids are zero-padded so that nothing wraps), at radii
// r_k = k dr out to half the shorter box side. The radial average is uniform in
// angle: the 2-D lag maps (sum of products, number of pairs) are sampled
// (bilinear) on the circle |r| = r_k, so the square grid of lags favours no
// direction. Frames are accumulated by summing both maps' circle averages;
// normalised() divides by C(0).
#include <limits>
#include <vector>

#include "cellfield/io/grid.hpp"

namespace cellfield::analysis {

class RadialCorrelation {
 public:
  // dr: bin width, length units (NaN = the grid spacing).
  explicit RadialCorrelation(double dr = std::numeric_limits<double>::quiet_NaN()) : dr_(dr) {}
  void add(const std::vector<double>& field, const io::Grid& grid);

  std::vector<double> r() const;           // bin centres
  std::vector<double> normalised() const;  // C(r) / C(0); NaN for empty bins
  std::vector<double> pairs() const { return count_; }
  double dr() const { return dr_; }
  int n_fields() const { return n_; }

 private:
  double dr_;
  int n_ = 0;
  std::vector<double> sum_, count_;
};

// Position of the first local minimum of c(r) (c[k-1] > c[k] <= c[k+1]), refined
// by the vertex of the parabola through the three points; NaN if none.
double first_minimum(const std::vector<double>& r, const std::vector<double>& c);

}  // namespace cellfield::analysis
