#pragma once
// Director fields from images, without segmentation (docs/image-orientation.md):
//  - the structure tensor of a grey-level image, J = G_sigma * (grad I grad I^T)
//    after a Gaussian pre-smoothing at the gradient scale; the director is the
//    eigenvector of the smaller eigenvalue (the direction along which the
//    intensity varies least: along fibres, stripes and cell outlines), the
//    order parameter the coherence (l1 - l2) / (l1 + l2);
//  - an angle map (a polarisation microscope's slow axis, OrientationJ's
//    orientation image), with an optional weight image (coherence,
//    retardance), coarse-grained with a Gaussian.
// Both give a NematicField: S11 + i S12 = order * exp(2 i theta), theta from
// +x toward +y in the frame of the grid (x = column, y = row), on which the
// detectors and the tracker of `analyze defects` run unchanged.
#include <string>
#include <vector>

#include "cellfield/analysis/nematic_field.hpp"
#include "cellfield/io/grid.hpp"
#include "cellfield/io/label_image.hpp"

namespace cellfield::analysis {

enum class OrientationMethod {
  cell_shape,        // per-cell tensors of a segmentation or a simulation (nematic_field)
  structure_tensor,  // a grey-level image
  angle_map,         // an angle image
};
// "cell-shape" | "structure-tensor" | "angle-map"
OrientationMethod parse_orientation(const std::string& name);
std::string orientation_name(OrientationMethod m);

enum class AngleUnit { unset, radians, degrees };
AngleUnit parse_angle_unit(const std::string& name);  // "rad" | "deg"

// How the angles of an angle map turn, seen on screen with row 0 at the top:
// counterclockwise (from +x toward the top row; the usual convention of
// image-analysis and polarisation software, mathematics with y up) or
// clockwise (from +x toward increasing row: cellfield's own frame, the `angle`
// of director.csv).
enum class AngleDirection { unset, counterclockwise, clockwise };
AngleDirection parse_angle_direction(const std::string& name);  // "ccw" | "cw"

inline constexpr double kDefaultSigmaPixels = 5.0;
inline constexpr double kDefaultGradientSigmaPixels = 1.0;
inline constexpr double kDefaultMinWeight = 0.1;

struct ImageOrientationOptions {
  OrientationMethod method = OrientationMethod::cell_shape;
  // Integration scale (structure tensor) or coarse-graining length (angle
  // map): the standard deviation of the Gaussian, length units.
  // NaN = kDefaultSigmaPixels pixels; 0 = no smoothing (angle maps only).
  double sigma = io::kNaN;
  // Structure tensor: standard deviation of the Gaussian pre-smoothing before
  // differentiation, length units. NaN = kDefaultGradientSigmaPixels pixels;
  // 0 = none (central differences of the raw image).
  double gradient_sigma = io::kNaN;
  AngleUnit angle_unit = AngleUnit::unset;                 // angle maps: required
  AngleDirection angle_direction = AngleDirection::unset;  // angle maps: required
  // Points whose local weight, relative to its mean over the frame, is below
  // this are not searched for defects. The weight is the energy tr J for the
  // structure tensor, the coarse-grained weight image for angle maps.
  double min_weight = kDefaultMinWeight;
};

// sigma / gradient_sigma with their defaults resolved (pixel size h), checked:
// Error (usage) naming --sigma / --gradient-sigma for values that are not
// finite, negative, larger than the image, or 0 where smoothing is needed.
ImageOrientationOptions resolve(const ImageOrientationOptions& o, double h, int nx, int ny);

struct StructureTensor {
  io::Grid grid;
  // Row-major nx * ny; intensity^2 / length^2.
  std::vector<double> jxx, jxy, jyy;
  // tr J at or below this is round-off of the FFT smoothing, not texture:
  // (1e-12 max|I| / h)^2.
  double floor = 0;
};

// The structure tensor of `image` (pixel size h, a bounded grid): the image
// pre-smoothed at gradient_sigma, central differences (one-sided at the
// edges), the products smoothed at sigma. Both Gaussians are normalised
// convolutions (divided by the smoothed image domain), so the edge of the
// image does not bias them. Lengths in the units of h. Refuses (InputError
// naming `where` and the pixel) non-finite pixel values.
StructureTensor structure_tensor(const io::GreyImage& image, double h, double gradient_sigma, double sigma,
                                 const std::string& where = "image");

// The nematic field of a structure tensor: S11 = (Jyy - Jxx) / tr J,
// S12 = -2 Jxy / tr J (|S| = coherence); coverage = tr J / <tr J> (the
// energy relative to its frame mean), valid where coverage >= min_weight.
// coarse_length = sigma.
NematicField structure_tensor_field(const StructureTensor& j, double sigma, double min_weight);

// The nematic field of an angle map with an optional weight (nullptr: 1):
// S = G*(w exp(2 i theta)) / G*(w) (normalised convolution; sigma = 0: none),
// coverage = (G*(w) / G*(domain)) / <w>, valid where coverage >= min_weight.
// NaN angles are missing measurements (weight 0). Refuses (InputError naming
// `where` / `weight_where` and the pixel) infinite angles, angles outside
// [-2 pi, 2 pi] (radians) or [-360, 360] (degrees), negative or non-finite
// weights, a weight image of another size, and a map without any finite angle
// of positive weight.
NematicField angle_map_field(const io::GreyImage& angle, const io::GreyImage* weight, double h,
                             const ImageOrientationOptions& opts, const std::string& where,
                             const std::string& weight_where = "weight");

}  // namespace cellfield::analysis
