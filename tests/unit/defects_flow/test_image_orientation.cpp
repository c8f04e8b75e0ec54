// Director fields from images (docs/image-orientation.md): the structure
// tensor on constructed data with known answers, streak images following a
// director with a +1/2 and a -1/2 at known places, angle maps in degrees and
// radians, and agreement with the cell-shape director on the same tissue.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <map>

#include "cellfield/analysis/defect_flow.hpp"
#include "cellfield/analysis/image_orientation.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/io/label_image.hpp"
#include "image_synth.hpp"
#include "nematic_synth.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"

using namespace cellfield;

namespace {

// Director angle difference wrapped into (-pi/2, pi/2].
double director_diff(double a, double b) {
  double d = std::remainder(a - b, M_PI);
  if (d <= -M_PI / 2) d += M_PI;
  return d;
}

// Interior points at least `margin` pixels from every edge.
template <class F>
void for_interior(int nx, int ny, int margin, F f) {
  for (int y = margin; y < ny - margin; ++y)
    for (int x = margin; x < nx - margin; ++x) f(x, y, std::size_t(y) * nx + x);
}

// ------------------------------------------------------------ known answers --

// A linear ramp I = a x + b y has the constant gradient (a, b): J = (a, b)(a, b)^T
// exactly, in intensity^2 / length^2 (pixel size 0.5).
TEST(StructureTensor, RampGivesTheOuterProductOfItsGradient) {
  const double h = 0.5, a = 0.7, b = -1.3;
  const int nx = 96, ny = 80;
  const io::GreyImage img = synth::grey_image(nx, ny, [&](double x, double y) { return a * x * h + b * y * h + 5; });
  const analysis::StructureTensor j = analysis::structure_tensor(img, h, 1.0 * h, 3.0 * h);
  double worst = 0;
  for_interior(nx, ny, 24, [&](int, int, std::size_t k) {
    worst = std::max({worst, std::abs(j.jxx[k] - a * a), std::abs(j.jxy[k] - a * b), std::abs(j.jyy[k] - b * b)});
  });
  std::printf("ramp: largest error of J at interior points %.3g (|J| ~ %.3g)\n", worst, a * a + b * b);
  EXPECT_LT(worst, 1e-9 * (a * a + b * b));
}

// A plane wave cos(k.r): every discrete gradient is a multiple of
// g = (sin(kx h), sin(ky h)) (central differences), so J is a multiple of
// g g^T: coherence 1 and the director perpendicular to g, exactly, away from
// the edges. (g differs from k by O((k h)^2): 0.011 rad at 16 pixels per
// wavelength, the discretisation error of the orientation.)
TEST(StructureTensor, PlaneWaveGivesCoherenceOneAndTheDirectorAlongTheCrests) {
  const int nx = 128, ny = 112;
  const double h = 1, k = 2 * M_PI / 16;
  for (double alpha : {0.0, 0.3, 1.1, -0.7, M_PI / 2, 2.5}) {
    const double kx = k * std::cos(alpha), ky = k * std::sin(alpha);
    const io::GreyImage img =
        synth::grey_image(nx, ny, [&](double x, double y) { return std::cos(kx * x + ky * y + 0.4); });
    const analysis::StructureTensor j = analysis::structure_tensor(img, h, 1.0, 4.0);
    const analysis::NematicField nf = analysis::structure_tensor_field(j, 4.0, 0.0);
    const double expect = std::atan2(std::sin(ky * h), std::sin(kx * h)) + M_PI / 2;
    double worst_angle = 0, worst_coh = 0, worst_cont = 0;
    for_interior(nx, ny, 40, [&](int x, int y, std::size_t q) {
      worst_angle = std::max(worst_angle, std::abs(director_diff(nf.director(x, y), expect)));
      worst_cont = std::max(worst_cont, std::abs(director_diff(nf.director(x, y), alpha + M_PI / 2)));
      worst_coh = std::max(worst_coh, std::abs(std::hypot(nf.s11[q], nf.s12[q]) - 1));
    });
    std::printf("plane wave alpha %.2f: angle error %.3g (vs continuum %.3g), coherence error %.3g\n", alpha,
                worst_angle, worst_cont, worst_coh);
    EXPECT_LT(worst_angle, 1e-9) << alpha;
    EXPECT_LT(worst_coh, 1e-9) << alpha;
    EXPECT_LT(worst_cont, 0.012) << alpha;
  }
}

// Two crossed waves cos(k x) + cos(k y): no preferred direction at scales
// above the wavelength; the coherence is exp(-(sigma k)^2)-small.
TEST(StructureTensor, CrossedWavesHaveNoCoherence) {
  const int nx = 128, ny = 128;
  const double k = 2 * M_PI / 8;
  const io::GreyImage img =
      synth::grey_image(nx, ny, [&](double x, double y) { return std::cos(k * x) + std::cos(k * y); });
  const analysis::NematicField nf = analysis::structure_tensor_field(analysis::structure_tensor(img, 1, 1, 6), 6, 0);
  double worst = 0;
  for_interior(nx, ny, 40, [&](int, int, std::size_t q) { worst = std::max(worst, std::hypot(nf.s11[q], nf.s12[q])); });
  std::printf("crossed waves: largest coherence %.3g\n", worst);
  EXPECT_LT(worst, 1e-8);
}

TEST(StructureTensor, RefusesNonFinitePixels) {
  io::GreyImage img = synth::grey_image(8, 8, [](double x, double) { return x; });
  img.values[3 * 8 + 5] = std::nan("");
  try {
    analysis::structure_tensor(img, 1, 1, 2, "'cells.tif'");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'cells.tif': pixel value nan at row 3, column 5"), std::string::npos)
        << e.what();
  }
}

// -------------------------------------------------- defects from a texture --

const synth::PointDefect kPlus{55, 64, 0.5}, kMinus{105, 64, -0.5};

double pair_theta(double x, double y) { return synth::director_angle({kPlus, kMinus}, 0.0, x, y); }

void expect_pair(const analysis::DefectAnalysisResult& res, double pos_tol, double axis_tol, const std::string& what) {
  ASSERT_EQ(res.defects.n_rows(), 2u) << what;
  for (std::size_t r = 0; r < 2; ++r) {
    const double q = res.defects.number(r, "charge");
    const synth::PointDefect& p = q > 0 ? kPlus : kMinus;
    const double x = res.defects.number(r, "x"), y = res.defects.number(r, "y");
    const double axis = res.defects.number(r, "axis");
    // By the mirror symmetry about y = 64 the +1/2 head points along +x, to
    // the -1/2 (the director is perpendicular to the line between them), and
    // one -1/2 arm along +x (the director is radial there): both axes are 0.
    const double axis_err = q > 0 ? std::abs(analysis::wrap_angle(axis)) : std::abs(std::remainder(axis, 2 * M_PI / 3));
    std::printf("%s: charge %+.1f at (%.2f, %.2f), %.2f px from (%.0f, %.0f), axis %.3f (error %.3f)\n", what.c_str(),
                q, x, y, std::hypot(x - p.x, y - p.y), p.x, p.y, axis, axis_err);
    EXPECT_LT(std::hypot(x - p.x, y - p.y), pos_tol) << what << " charge " << q;
    EXPECT_LT(axis_err, axis_tol) << what << " charge " << q;
  }
  EXPECT_EQ(res.summary["n_plus"], 1) << what;
  EXPECT_EQ(res.summary["n_minus"], 1) << what;
}

TEST(ImageDefects, StreaksAlongADirectorGiveItsDefectsAndAxes) {
  const int nx = 160, ny = 128;
  for (unsigned seed : {1u, 2u, 3u}) {
    const io::GreyImage img = synth::streak_image(nx, ny, pair_theta, 6.0, seed);
    synth::VectorGreySource src({img});
    analysis::DefectAnalysisOptions opts;
    opts.image.method = analysis::OrientationMethod::structure_tensor;
    opts.image.sigma = 6;
    const analysis::DefectAnalysisResult res = analysis::analyze_image_defects(src, nullptr, opts);
    expect_pair(res, 4.0, 0.25, "streaks seed " + std::to_string(seed));
    EXPECT_EQ(res.summary["orientation"], "structure-tensor");
    EXPECT_EQ(res.summary["methods_unmatched"], 0);
    // The director away from the cores follows the constructed one.
    const auto& d = res.director;
    double sum = 0;
    long n = 0;
    for (std::size_t r = 0; r < d.n_rows(); ++r) {
      const double x = d.number(r, "x"), y = d.number(r, "y");
      if (std::hypot(x - kPlus.x, y - kPlus.y) < 15 || std::hypot(x - kMinus.x, y - kMinus.y) < 15) continue;
      sum += std::abs(director_diff(d.number(r, "angle"), pair_theta(x, y)));
      ++n;
    }
    std::printf("seed %u: mean |director error| %.4f rad over %ld points\n", seed, sum / n, n);
    EXPECT_LT(sum / n, 0.08);
  }
}

// A movie: one streak image of a wider field, cropped 2 pixels further right
// every frame (the texture moves left by 2 pixels per frame, 0.5 time units):
// one track per defect, velocity (-4, 0).
TEST(ImageDefects, MovieIsTracked) {
  const int nx = 160, ny = 128, shift = 2, n = 4;
  const io::GreyImage wide = synth::streak_image(
      nx + shift * n, ny, [](double x, double y) { return pair_theta(x - 4, y); }, 6.0, 11u);
  std::vector<io::GreyImage> frames;
  for (int k = 0; k < n; ++k)
    frames.push_back(
        synth::grey_image(nx, ny, [&](double x, double y) { return wide.at(int(x) + shift * k, int(y)); }));
  synth::VectorGreySource src(frames, 1.0, 0.5);
  analysis::DefectAnalysisOptions opts;
  opts.image.method = analysis::OrientationMethod::structure_tensor;
  opts.image.sigma = 6;
  const analysis::DefectAnalysisResult res = analysis::analyze_image_defects(src, nullptr, opts);
  EXPECT_EQ(res.tracks.n_rows(), 2u);
  ASSERT_EQ(res.steps.n_rows(), 2u * (n - 1));
  double worst = 0;
  for (std::size_t r = 0; r < res.steps.n_rows(); ++r)
    worst = std::max(worst, std::hypot(res.steps.number(r, "vx") + 4.0, res.steps.number(r, "vy")));
  std::printf("movie: largest velocity error %.3g (speed 4)\n", worst);
  EXPECT_LT(worst, 0.05);
  EXPECT_EQ(res.summary["n_creations"], 0);
}

// ---------------------------------------------------------------- angle maps --

io::GreyImage angle_map(double scale, double sign) {
  return synth::grey_image(160, 128, [&](double x, double y) {
    // Wrapped into (-pi/2, pi/2] as microscopes write them.
    double t = std::remainder(pair_theta(x, y), M_PI);
    return sign * t * scale;
  });
}

analysis::DefectAnalysisResult angle_defects(const io::GreyImage& map, analysis::AngleUnit unit,
                                             analysis::AngleDirection dir, double sigma,
                                             const io::GreyImage* weight = nullptr) {
  synth::VectorGreySource src({map}), w(weight ? std::vector<io::GreyImage>{*weight} : std::vector<io::GreyImage>{});
  analysis::DefectAnalysisOptions opts;
  opts.image.method = analysis::OrientationMethod::angle_map;
  opts.image.sigma = sigma;
  opts.image.angle_unit = unit;
  opts.image.angle_direction = dir;
  return analysis::analyze_image_defects(src, weight ? &w : nullptr, opts);
}

TEST(AngleMap, DegreesAndRadiansGiveTheSameDefects) {
  using analysis::AngleDirection;
  using analysis::AngleUnit;
  for (double sigma : {0.0, 4.0}) {
    const auto rad = angle_defects(angle_map(1, 1), AngleUnit::radians, AngleDirection::clockwise, sigma);
    const auto deg = angle_defects(angle_map(180 / M_PI, 1), AngleUnit::degrees, AngleDirection::clockwise, sigma);
    // Counterclockwise angles are the negated ones.
    const auto ccw =
        angle_defects(angle_map(180 / M_PI, -1), AngleUnit::degrees, AngleDirection::counterclockwise, sigma);
    const std::string what = "angle map sigma " + std::to_string(sigma);
    expect_pair(rad, sigma > 0 ? 1.0 : 0.75, 0.05, what);
    for (const auto* other : {&deg, &ccw}) {
      ASSERT_EQ(other->defects.n_rows(), rad.defects.n_rows());
      for (std::size_t r = 0; r < rad.defects.n_rows(); ++r)
        for (const char* c : {"x", "y", "charge", "axis"})
          EXPECT_NEAR(other->defects.number(r, c), rad.defects.number(r, c), 1e-9) << what << c;
    }
    EXPECT_EQ(deg.summary["angle_unit"], "deg");
    EXPECT_TRUE(deg.warnings.empty());
  }
}

// A -1/2 on the symmetry line y = 48, a grid row: its zero lies on an edge
// shared by two triangles, where round-off once put it outside both (found by
// the winding cross-check only; methods_unmatched 1).
TEST(AngleMap, ZeroOnAGridLineIsFound) {
  const std::vector<synth::PointDefect> put{{40, 48, 0.5}, {90, 48, -0.5}};
  const io::GreyImage map = synth::grey_image(
      130, 96, [&](double x, double y) { return std::remainder(synth::director_angle(put, 0.0, x, y), M_PI); });
  const io::GreyImage w = synth::grey_image(130, 96, [](double x, double) { return 1.0 + 0.5 * std::cos(0.05 * x); });
  const auto res = angle_defects(map, analysis::AngleUnit::radians, analysis::AngleDirection::clockwise, 3.0, &w);
  ASSERT_EQ(res.defects.n_rows(), 2u);
  EXPECT_EQ(res.summary["methods_unmatched"], 0);
  EXPECT_NEAR(res.defects.number(1, "x"), 90, 1.0);  // the weight gradient moves it by 0.51
  EXPECT_EQ(res.defects.number(1, "y"), 48);
}

TEST(AngleMap, WeightRestrictsTheSearch) {
  // Zero weight on the left third: the +1/2 at x = 55 is not measured there.
  const io::GreyImage w = synth::grey_image(160, 128, [](double x, double) { return x < 70 ? 0.0 : 2.5; });
  const auto res =
      angle_defects(angle_map(1, 1), analysis::AngleUnit::radians, analysis::AngleDirection::clockwise, 3.0, &w);
  ASSERT_EQ(res.defects.n_rows(), 1u);
  EXPECT_EQ(res.defects.number(0, "charge"), -0.5);
  EXPECT_LT(std::hypot(res.defects.number(0, "x") - kMinus.x, res.defects.number(0, "y") - kMinus.y), 1.0);
  EXPECT_LT(res.summary["valid_fraction"].get<double>(), 0.6);
  EXPECT_FALSE(res.warnings.empty());
}

TEST(AngleMap, RefusesBadInput) {
  using analysis::AngleDirection;
  using analysis::AngleUnit;
  auto message = [](auto f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // Degrees read as radians.
  EXPECT_NE(message([] {
              angle_defects(angle_map(180 / M_PI, 1), AngleUnit::radians, AngleDirection::clockwise, 2);
            }).find("is the map in degrees?"),
            std::string::npos);
  // Unit or direction not stated.
  EXPECT_NE(message([] {
              angle_defects(angle_map(1, 1), AngleUnit::unset, AngleDirection::clockwise, 2);
            }).find("--angle-unit"),
            std::string::npos);
  EXPECT_NE(message([] {
              angle_defects(angle_map(1, 1), AngleUnit::radians, AngleDirection::unset, 2);
            }).find("--angle-direction"),
            std::string::npos);
  const io::GreyImage small = synth::grey_image(10, 10, [](double, double) { return 1.0; });
  EXPECT_NE(message([&] {
              angle_defects(angle_map(1, 1), AngleUnit::radians, AngleDirection::clockwise, 2, &small);
            }).find("is 10x10 pixels but the angle map"),
            std::string::npos);
  const io::GreyImage neg = synth::grey_image(160, 128, [](double x, double) { return x < 3 ? -1.0 : 1.0; });
  EXPECT_NE(message([&] {
              angle_defects(angle_map(1, 1), AngleUnit::radians, AngleDirection::clockwise, 2, &neg);
            }).find("is not a finite non-negative number"),
            std::string::npos);
  // Radians given as degrees: warned, not refused.
  const auto res = angle_defects(angle_map(1, 1), AngleUnit::degrees, AngleDirection::clockwise, 2);
  ASSERT_EQ(res.warnings.size(), 1u);
  EXPECT_NE(res.warnings[0].find("is the map in radians?"), std::string::npos);
}

// -------------------------------------- agreement with the cell-shape field --

// Sparse elliptical cells aligned along a +1/2 / -1/2 pair (the tissue of
// test_sparse_defects, with smaller cells that do not overlap: overlapping
// ellipses cut each other, and the cut edges are outlines across the
// director), segmented (labels) and as a membrane image (their outlines): the
// same two defects from both.
TEST(ImageDefects, OutlinesAgreeWithCellShapesOnConstructedTissue) {
  const std::vector<synth::PointDefect> put{{90, 120, 0.5}, {170, 120, -0.5}};
  const synth::SparseTissue t = synth::sparse_tissue(260, 240, 9.0, 4.4, 2.2, put);
  std::vector<io::Frame> frames{io::frame_from_labels(t.image, {}, 0, "tissue.tif")};
  synth::VectorSource cells(std::move(frames), false);
  const analysis::DefectAnalysisResult by_cells = analysis::analyze_defects(cells, {});
  const double r = by_cells.summary["mean_cell_radius"].get<double>();
  synth::VectorGreySource img({synth::outline_image(t.image)});
  analysis::DefectAnalysisOptions opts;
  opts.image.method = analysis::OrientationMethod::structure_tensor;
  opts.image.sigma = by_cells.summary["coarse_length"].get<double>();
  opts.image.min_weight = 0.0;
  const analysis::DefectAnalysisResult by_image = analysis::analyze_image_defects(img, nullptr, opts);
  std::printf("constructed tissue: R = %.2f px, cells: %zu defects, outlines: %zu defects\n", r,
              by_cells.defects.n_rows(), by_image.defects.n_rows());
  ASSERT_EQ(by_image.defects.n_rows(), 2u);
  ASSERT_EQ(by_cells.defects.n_rows(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const double q = by_image.defects.number(i, "charge");
    const std::size_t j = by_cells.defects.number(0, "charge") == q ? 0 : 1;
    const double dx = by_image.defects.number(i, "x") - by_cells.defects.number(j, "x");
    const double dy = by_image.defects.number(i, "y") - by_cells.defects.number(j, "y");
    const double da =
        q > 0 ? analysis::wrap_angle(by_image.defects.number(i, "axis") - by_cells.defects.number(j, "axis"))
              : std::remainder(by_image.defects.number(i, "axis") - by_cells.defects.number(j, "axis"), 2 * M_PI / 3);
    const synth::PointDefect& p = q > 0 ? put[0] : put[1];
    std::printf(
        "  charge %+.1f: %.2f px apart, axes %.3f rad apart; image %.2f px, cells %.2f px "
        "from where it was put\n",
        q, std::hypot(dx, dy), da,
        std::hypot(by_image.defects.number(i, "x") - p.x, by_image.defects.number(i, "y") - p.y),
        std::hypot(by_cells.defects.number(j, "x") - p.x, by_cells.defects.number(j, "y") - p.y));
    EXPECT_LT(std::hypot(dx, dy), r);
    EXPECT_LT(std::abs(da), 0.3);
  }
}

// The EpiTools epithelium (data/epitools): no grey-level image of it is
// shipped, so its membranes are rendered from the label image. The director of
// the outlines at sigma = R agrees with the cell-shape director at
// coarse-length R where the cells are ordered.
struct Agreement {
  double weighted_cos = 0;  // order-weighted <cos 2 dtheta>
  double close = 0;         // fraction within 15 degrees where the cell order >= 0.2
  long n = 0;
  std::size_t n_cells = 0, n_image = 0;  // defects
};

Agreement epitools_agreement(double coarse_factor, double sigma_factor) {
  const io::LabelImage labels =
      io::read_label_image(std::string(CELLFIELD_SHARED_DATA) + "/epitools/test_image-projected-segmented.tif");
  std::vector<io::Frame> frames{io::frame_from_labels(labels, {}, 0, "epitools")};
  synth::VectorSource cells(std::move(frames), false);
  // R of this image (docs/analysis.md), to set both scales.
  const double r = analysis::analyze_defects(cells, {}).summary["mean_cell_radius"].get<double>();
  analysis::DefectAnalysisOptions copts;
  copts.director_spacing = 1;
  copts.nematic.coarse_length = coarse_factor * r;
  const analysis::DefectAnalysisResult by_cells = analysis::analyze_defects(cells, copts);
  synth::VectorGreySource img({synth::outline_image(labels)});
  analysis::DefectAnalysisOptions opts = copts;
  opts.image.method = analysis::OrientationMethod::structure_tensor;
  opts.image.sigma = sigma_factor * r;
  opts.image.min_weight = 0.0;
  const analysis::DefectAnalysisResult by_image = analysis::analyze_image_defects(img, nullptr, opts);
  // Both director tables sample every pixel; compare where both are valid.
  std::map<std::pair<long, long>, std::pair<double, double>> cell_dir;
  for (std::size_t i = 0; i < by_cells.director.n_rows(); ++i)
    cell_dir[{std::lround(by_cells.director.number(i, "x")), std::lround(by_cells.director.number(i, "y"))}] = {
        by_cells.director.number(i, "angle"), by_cells.director.number(i, "order")};
  double wsum = 0, csum = 0;
  long n_close = 0, n_ordered = 0;
  Agreement a;
  for (std::size_t i = 0; i < by_image.director.n_rows(); ++i) {
    const auto it =
        cell_dir.find({std::lround(by_image.director.number(i, "x")), std::lround(by_image.director.number(i, "y"))});
    if (it == cell_dir.end()) continue;
    const double d = director_diff(by_image.director.number(i, "angle"), it->second.first);
    const double w = by_image.director.number(i, "order") * it->second.second;
    wsum += w;
    csum += w * std::cos(2 * d);
    ++a.n;
    if (it->second.second >= 0.2) {
      ++n_ordered;
      n_close += std::abs(d) < M_PI / 12;
    }
  }
  a.weighted_cos = csum / wsum;
  a.close = double(n_close) / double(std::max(1L, n_ordered));
  a.n_cells = by_cells.defects.n_rows();
  a.n_image = by_image.defects.n_rows();
  std::printf(
      "epitools, cells at %.0f R, outlines at sigma %.0f R (R = %.2f px): %ld common points, "
      "order-weighted <cos 2 dtheta> = %.3f, %.1f %% within 15 degrees where the cell "
      "order >= 0.2 (%ld points); defects: cells %zu, outlines %zu\n",
      coarse_factor, sigma_factor, r, a.n, a.weighted_cos, 100 * a.close, n_ordered, a.n_cells, a.n_image);
  return a;
}

// The EpiTools epithelium (data/epitools): no grey-level image of it is
// shipped, so its membranes are rendered from the label image. The director of
// the outlines agrees with the cell-shape director (an unrelated field would
// give <cos 2 dtheta> near 0); measured 0.731 / 67.9 % at R and R, 0.835 /
// 72.5 % at 2R and 2R (the structure tensor of outlines needs a window
// spanning a cell and its neighbours to see a cell's shape).
TEST(ImageDefects, OutlinesAgreeWithCellShapesOnARealEpithelium) {
  const Agreement at_r = epitools_agreement(1, 1);
  EXPECT_GT(at_r.n, 40000);
  EXPECT_GT(at_r.weighted_cos, 0.70);
  EXPECT_GT(at_r.close, 0.64);
  const Agreement at_2r = epitools_agreement(2, 2);
  EXPECT_GT(at_2r.weighted_cos, 0.80);
  EXPECT_GT(at_2r.close, 0.69);
}

// Through the executable: the streak image as a 16-bit TIFF with a pixel size,
// and the exact director as angle maps in degrees (ccw) and radians (cw).
std::vector<std::vector<std::string>> read_rows(const std::string& path) {
  std::ifstream f(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(f, line)) {
    std::vector<std::string> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

TEST(ImageDefects, ThroughTheApp) {
  synth::TempDir tmp;
  const io::GreyImage img = synth::streak_image(160, 128, pair_theta, 6.0, 2u);
  std::vector<double> px(img.values.size());
  for (std::size_t i = 0; i < px.size(); ++i) px[i] = std::round(65535 * img.values[i]);
  io::write_tiff_stack(tmp.file("streaks.tif"), 160, 128, {px}, io::TiffSample::u16);
  // `cellfield analyze defects INPUT OPTIONS` into tmp/OUT: its exit code.
  auto analyze = [&](const std::string& input, const std::string& options, const std::string& out) {
    const std::string cmd = std::string(CELLFIELD_EXE) + " analyze defects " + tmp.file(input) + " " + options +
                            " --no-figures -q --out " + tmp.file(out) + " > /dev/null";
    return std::system(cmd.c_str());
  };
  ASSERT_EQ(analyze("streaks.tif", "--orientation structure-tensor --sigma 3 --pixel-size 0.5um", "st"), 0);
  const auto rows = read_rows(tmp.file("st/defects.csv"));
  ASSERT_EQ(rows.size(), 3u);  // header + the two defects
  EXPECT_EQ(rows[0][0], "frame");
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const double x = std::stod(rows[r][1]), y = std::stod(rows[r][2]), q = std::stod(rows[r][3]);
    const synth::PointDefect& p = q > 0 ? kPlus : kMinus;
    EXPECT_LT(std::hypot(x - 0.5 * p.x, y - 0.5 * p.y), 0.5 * 4.0) << "charge " << q;
  }
  const io::GreyImage deg = angle_map(-180 / M_PI, 1), rad = angle_map(1, 1);
  io::write_tiff_stack(tmp.file("deg.tif"), 160, 128, {deg.values}, io::TiffSample::f32);
  io::write_tiff_stack(tmp.file("rad.tif"), 160, 128, {rad.values}, io::TiffSample::f64);
  ASSERT_EQ(analyze("deg.tif", "--orientation angle-map --angle-unit deg --angle-direction ccw", "deg"), 0);
  ASSERT_EQ(analyze("rad.tif", "--orientation angle-map --angle-unit rad --angle-direction cw", "rad"), 0);
  const auto a = read_rows(tmp.file("deg/defects.csv")), b = read_rows(tmp.file("rad/defects.csv"));
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(b.size(), 3u);
  // float32 degrees against float64 radians: the same defects to 1e-4 pixel.
  for (std::size_t r = 1; r < 3; ++r) {
    EXPECT_EQ(a[r][3], b[r][3]);
    for (int c : {1, 2, 4}) EXPECT_NEAR(std::stod(a[r][std::size_t(c)]), std::stod(b[r][std::size_t(c)]), 1e-4);
  }
}

}  // namespace
