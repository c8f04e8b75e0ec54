#pragma once
// The global nematic field S(x) = sum_i S_i phit_i(x) on the frame's grid
// (docs/defects-and-flow.md), optionally coarse-grained with a Gaussian and
// normalised by the coarse-grained coverage (docs/defects-and-flow.md), and
// small helpers for fields on a grid (bilinear sampling, periodic-aware).
//
// S is stored by its two independent components (S11, S12); S22 = -S11. The
// director angle is theta = atan2(S12, S11) / 2, measured from +x toward +y in
// the frame of the grid (for images x = column, y = row).
#include <complex>
#include <string>
#include <vector>

#include "cellfield/analysis/geometry.hpp"
#include "cellfield/io/frame.hpp"

namespace cellfield::analysis {

// Which per-cell tensor enters S.
enum class CellTensor {
  shape,      // S_i of docs/models.md (integral of phase-field gradients): simulations
  moment,     // traceless part of the second-moment tensor M, divided by tr(M)/2: robust on pixel masks
  automatic,  // shape for simulations, moment for label images
};
CellTensor parse_cell_tensor(const std::string& name);  // "shape" | "moment" | "auto"

inline constexpr double kDefaultMinCoverage = 0.2;

struct NematicOptions {
  // Standard deviation of the Gaussian coarse-graining, length units.
  // NaN = the default, the mean cell radius sqrt(<A>/pi); 0 = no smoothing.
  double coarse_length = io::kNaN;
  CellTensor tensor = CellTensor::automatic;
  // With smoothing, grid points where the coarse-grained coverage (the
  // fraction of the domain near the point covered by cells, see `coverage`)
  // is below this are not used for defects (empty background, sparse cells).
  double min_coverage = kDefaultMinCoverage;
};

struct NematicField {
  io::Grid grid;  // the frame's grid
  // Row-major nx * ny. With smoothing: G*(sum_i S_i phit_i) / G*(sum_i phit_i),
  // the coverage-weighted mean of the cells' tensors near each point (0 where
  // no cell is near); without: the raw sum_i S_i phit_i of the paper.
  std::vector<double> s11, s12;
  // With smoothing: G*(sum_i phit_i) / G*(domain), the fraction of the domain
  // (the grid, or its `allowed` points) within the kernel that cells cover;
  // without: sum_i phit_i.
  std::vector<double> coverage;
  std::vector<unsigned char> valid;  // 1 where defects may be detected
  double covered_fraction = 0;       // mean of sum_i phit_i over the domain (before smoothing)
  double valid_fraction = 0;         // valid points / domain points
  double coarse_length = 0;          // as used, length units
  double mean_cell_radius = 0;       // sqrt(<A>/pi), length units

  std::complex<double> f(int ix, int iy) const {  // S11 + i S12
    const std::size_t k = std::size_t(iy) * grid.nx + ix;
    return {s11[k], s12[k]};
  }
  double director(int ix, int iy) const;  // radians in (-pi/2, pi/2]
};

// Mean cell radius sqrt(<A>/pi) of the shapes (length units), 0 without cells.
double mean_cell_radius(const std::vector<CellShape>& shapes);

// Refuses (cellfield::Error, usage) a coarse-graining length that is not
// finite, negative, larger than the domain, or, for label images (`is_image`),
// below one pixel: the tensor of pixel masks is piecewise constant with gaps
// between cells, and every junction and gap would make spurious defects.
void check_coarse_length(double length, const io::Grid& grid, bool is_image);

// `is_image`: the frame comes from label images (selects the tensor under
// CellTensor::automatic). Checks the coarse length as above.
NematicField nematic_field(const io::Frame& frame, const std::vector<CellShape>& shapes, const NematicOptions& opts,
                           bool is_image);

// Gaussian smoothing of several fields of the same grid at once (FFTW; the
// analytic Gaussian transfer function). Periodic grids wrap; bounded grids are
// zero-padded by 4 sigma, so nothing wraps around. sigma in length units.
void gaussian_smooth(std::vector<std::vector<double>*> fields, const io::Grid& grid, double sigma);

// Bilinear interpolation of a row-major field at physical (x, y). Periodic
// grids wrap; on bounded grids points outside [0, (n-1) h] give NaN. NaN
// corners give NaN.
double sample_bilinear(const std::vector<double>& field, const io::Grid& grid, double x, double y);

}  // namespace cellfield::analysis
