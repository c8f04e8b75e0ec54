// The whole pipeline of `cellfield analyze cells` from files on disk.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/analysis/statistics.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/io/flood_fill.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"
#include "cellfield/io/trajectory.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"

using namespace cellfield;

TEST(AnalyzeCells, SquareGridStackSummary) {
  synth::TempDir tmp;
  const io::LabelImage img = synth::square_grid(6, 5, 12, 2);
  io::write_label_tiff(tmp.file("grid.tif"), {img, img});
  io::ImageOptions io_opts;
  io_opts.pixel_size = 0.25;
  const auto src = io::open_frame_source(tmp.file("grid.tif"), io_opts);
  analysis::CellAnalysisOptions opts;
  const auto res = analysis::analyze_cells(*src, opts);
  const auto& s = res.summary;
  EXPECT_EQ(s["n_frames"], 2);
  EXPECT_EQ(s["n_cells"], 60);
  EXPECT_EQ(s["n_cells_used"], 2 * 4 * 3);  // interior cells only
  EXPECT_EQ(s["mean_q"], 4.0);
  EXPECT_EQ(s["P_q"]["4"], 1.0);
  EXPECT_EQ(s["mu"], 4.0);
  EXPECT_EQ(s["phase"], "liquid");
  EXPECT_EQ(s["n_vertices"], 2 * 5 * 4);
  EXPECT_EQ(s["n_rosettes"], s["n_vertices"]);
  EXPECT_EQ(s["rosette_ratio"], 1.0);
  EXPECT_EQ(s["mean_aspect_ratio"], 1.0);
  // Identical aspect ratios: no shape variability to fit; reported, not fatal.
  EXPECT_TRUE(s["k_gamma"].is_null());
  EXPECT_TRUE(s.contains("k_gamma_ci"));
  // Columns named by the issue, in physical units.
  for (const char* c :
       {"frame", "label", "x", "y", "area", "perimeter", "aspect_ratio", "orientation", "q", "on_border", "psi6"})
    EXPECT_NO_THROW(res.cells.column(c)) << c;
  EXPECT_EQ(res.vertices.columns()[0], "frame");
  EXPECT_DOUBLE_EQ(res.cells.number(0, "area"), 144 * 0.0625);
  EXPECT_DOUBLE_EQ(res.cells.number(0, "x"), 5.5 * 0.25);
  // Label movie without kept identities: cells are tracked by overlap.
  EXPECT_EQ(res.cells.number(0, "track"), res.cells.number(30, "track"));
  EXPECT_DOUBLE_EQ(res.cells.number(30, "vx"), 0.0);
  ASSERT_EQ(res.tracks.n_rows(), 30u);
  EXPECT_EQ(res.tracks.number(0, "n_frames"), 2);
  EXPECT_EQ(res.summary["n_tracks"], 30);
}

TEST(AnalyzeCells, RosetteRatioAgainstTheMergeLength) {
  // Bricks whose rows are shifted by 4 pixels: pairs of three-fold junctions
  // 4 pixels apart (tests/unit/analysis/test_cell_topology.cpp). Merged within
  // 8 pixels every vertex away from the image edge is a rosette; within 1.5 none is.
  synth::TempDir tmp;
  const io::LabelImage img = synth::brick_wall(8, 6, 24, 24, 4);
  io::write_label_tiff(tmp.file("bricks.tif"), {img, img});
  const auto src = io::open_frame_source(tmp.file("bricks.tif"), {});
  const double radius = std::sqrt(192.0 * 144.0 / 51.0 / M_PI);  // 51 cells
  analysis::CellAnalysisOptions opts;
  opts.rosette_radius_fractions = {1.5 / radius, 8.0 / radius};
  const auto s = analysis::analyze_cells(*src, opts).summary;
  const auto& by = s["rosette_ratio_by_merge_length"];
  ASSERT_EQ(by.size(), 2u);
  EXPECT_NEAR(by[0]["merge_length"].get<double>(), 1.5, 1e-12);
  EXPECT_NEAR(by[1]["radius_fraction"].get<double>(), 8.0 / radius, 1e-15);
  EXPECT_EQ(by[0]["n_rosettes"], 0);
  EXPECT_EQ(by[0]["n_vertices"], s["n_vertices"]);  // the default merge length is 1.5 pixels too
  EXPECT_EQ(by[0]["rosette_ratio"], 0.0);
  EXPECT_GT(by[1]["n_vertices"].get<int>(), 0);
  EXPECT_EQ(by[1]["n_rosettes"], by[1]["n_vertices"]);
  EXPECT_EQ(by[1]["rosette_ratio"], 1.0);
  // The default fractions are reported without being asked for.
  EXPECT_EQ(analysis::analyze_cells(*src, {}).summary["rosette_ratio_by_merge_length"].size(), 4u);
  analysis::CellAnalysisOptions bad;
  bad.rosette_radius_fractions = {0.1, -1};
  EXPECT_THROW(analysis::analyze_cells(*src, bad), InputError);
}

TEST(AnalyzeCells, CellsTouchingAWallAreFlagged) {
  // A square grid inside a mask that forbids the left 20 pixel columns: the
  // cells of the first column (x = 20..31) touch that wall.
  const io::LabelImage img = synth::square_grid(6, 5, 12, 0, 20);
  io::Frame f = io::frame_from_labels(img, {}, 0, "walled");
  f.allowed.assign(std::size_t(img.nx) * img.ny, 1);
  for (int y = 0; y < img.ny; ++y)
    for (int x = 0; x < 20; ++x) f.allowed[std::size_t(y) * img.nx + x] = 0;
  analysis::CellAnalysisOptions no_rim;
  no_rim.rim = analysis::RimCells::off;
  const auto fa = analysis::analyze_frame(f, no_rim);
  for (std::size_t i = 0; i < f.cells.size(); ++i) {
    const int col = (f.cells[i].label - 1) % 6;
    // The image border is 20 pixels away everywhere except the wall side.
    EXPECT_EQ(fa.shapes[i].geometry.on_border, col == 0) << "cell " << f.cells[i].label;
  }
  // With rim cells (the default) the other outer cells, which face 20 pixels
  // of unlabelled background, are flagged too.
  const auto rim = analysis::analyze_frame(f, {});
  for (std::size_t i = 0; i < f.cells.size(); ++i) {
    const int col = (f.cells[i].label - 1) % 6, row = (f.cells[i].label - 1) / 6;
    const bool outer = col == 0 || col == 5 || row == 0 || row == 4;
    EXPECT_EQ(rim.shapes[i].geometry.on_border, outer) << "cell " << f.cells[i].label;
  }
}

TEST(AnalyzeCells, RefusesNonFinitePhaseFields) {
  io::Frame f = io::frame_from_labels(synth::square_grid(2, 2, 6, 0), {}, 3, "broken.h5");
  f.cells[1].phi[5] = std::numeric_limits<float>::quiet_NaN();
  try {
    analysis::analyze_frame(f, {});
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.h5' frame 3: cell 2 has non-finite"), std::string::npos) << e.what();
  }
}

TEST(AnalyzeCells, PiecesOfARegionAreFourConnected) {
  // Two 5 x 5 squares on a 16 x 8 grid, at x = 1..5 and x = 9..13.
  const int w = 16, h = 8;
  std::vector<float> v(std::size_t(w) * h, -1.0f);
  auto fill = [&](int x0, int x1, int y0, int y1) {
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) v[std::size_t(y) * w + x] = 1.0f;
  };
  fill(1, 5, 1, 5);
  fill(9, 13, 1, 5);
  EXPECT_EQ(io::pieces_above(v.data(), w, h, 0.0f), (std::vector<long>{25, 25}));
  // A one-point-wide neck joins them ...
  fill(6, 8, 3, 3);
  EXPECT_EQ(io::pieces_above(v.data(), w, h, 0.0f), (std::vector<long>{53}));
  // ... a point touching only diagonally does not; the larger piece comes first.
  v[std::size_t(3) * w + 8] = -1.0f;  // the neck (6..7, 3) now ends diagonally to (8, 2)
  v[std::size_t(2) * w + 8] = 1.0f;
  EXPECT_EQ(io::pieces_above(v.data(), w, h, 0.0f), (std::vector<long>{27, 26}));
  // The level counts: nothing lies above 1.
  EXPECT_TRUE(io::pieces_above(v.data(), w, h, 1.0f).empty());
}

TEST(AnalyzeCells, ACellInTwoPiecesIsCounted) {
  // A 3 x 3 grid of squares in which the last square carries the first one's
  // label: cell 1 is in two pieces, the other seven are whole.
  io::LabelImage img = synth::square_grid(3, 3, 12, 2);
  for (auto& l : img.labels)
    if (l == 9) l = 1;
  const io::Frame f = io::frame_from_labels(img, {}, 0, "split");
  const auto fa = analysis::analyze_frame(f, {});
  ASSERT_EQ(f.cells.size(), 8u);
  for (std::size_t i = 0; i < f.cells.size(); ++i) EXPECT_EQ(fa.pieces[i], f.cells[i].label == 1 ? 2 : 1);

  synth::TempDir tmp;
  io::write_label_tiff(tmp.file("split.tif"), {img, img, synth::square_grid(3, 3, 12, 2)});
  const auto src = io::open_frame_source(tmp.file("split.tif"), {});
  const auto res = analysis::analyze_cells(*src, {});
  EXPECT_EQ(res.summary["n_cells_in_pieces"], 2);
  EXPECT_EQ(res.summary["cells_in_pieces_max"], 1);
  EXPECT_DOUBLE_EQ(res.summary["cells_in_pieces_fraction"].get<double>(), 2.0 / (8 + 8 + 9));
  long in_pieces = 0;
  for (std::size_t r = 0; r < res.cells.n_rows(); ++r) in_pieces += res.cells.number(r, "pieces") == 2;
  EXPECT_EQ(in_pieces, 2);
}

TEST(AnalyzeCells, EveryKGammaVariableIsFittedSideBySide) {
  // A jittered hexagonal Voronoi tiling: cells of varied shapes.
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> jitter(-3.0, 3.0);
  auto sites = synth::hex_sites(170, 150, 16.0);
  for (auto& p : sites) p[0] += jitter(gen), p[1] += jitter(gen);
  synth::TempDir tmp;
  io::write_label_tiff(tmp.file("vor.tif"), {synth::voronoi_labels(170, 150, sites)});
  const auto src = io::open_frame_source(tmp.file("vor.tif"), {});
  analysis::CellAnalysisOptions opts;
  opts.kgamma = analysis::KGammaVariable::shape;
  const auto res = analysis::analyze_cells(*src, opts);
  const auto& s = res.summary;
  EXPECT_EQ(s["k_gamma_variable"], "shape");
  const auto& by = s["k_gamma_by_variable"];
  for (const char* v : {"ar", "atia", "eigen", "shape"}) ASSERT_TRUE(by.contains(v)) << v;
  // The chosen variable's fit is the one of the side-by-side entry ...
  EXPECT_EQ(by["shape"]["k"], s["k_gamma"]);
  EXPECT_EQ(by["shape"]["n"], s["k_gamma_n"]);
  // ... and it is the fit of s = |(S11, S12)| over the cells in the statistics,
  // and of AR for `ar`.
  std::vector<double> shape, ar;
  for (std::size_t r = 0; r < res.cells.n_rows(); ++r) {
    if (res.cells.number(r, "on_border") != 0) continue;
    shape.push_back(std::hypot(res.cells.number(r, "S11"), res.cells.number(r, "S12")));
    ar.push_back(res.cells.number(r, "aspect_ratio"));
  }
  ASSERT_GT(shape.size(), 30u);
  // (The same samples in another order of summation: equal to 1e-12.)
  EXPECT_NEAR(by["shape"]["k"].get<double>() / analysis::fit_k_gamma(shape).k, 1.0, 1e-12);
  EXPECT_NEAR(by["ar"]["k"].get<double>() / analysis::fit_k_gamma(ar).k, 1.0, 1e-12);
  EXPECT_NE(by["ar"]["k"], by["shape"]["k"]);
}

TEST(AnalyzeCells, PhaseFieldGeometryDoesNotDependOnThePadding) {
  // An elliptical phase-field cell whose far field is -0.998, as a conserved
  // run's drifts, on a 64-point patch and re-embedded (padded with its far
  // field) in 128 points, as a trajectory does when another cell's patch
  // grew: the same area, centre and aspect ratio. With the plain weight
  // (1 + phi)/2 the padding's 12 288 points of weight 0.001 added 0.28 to the
  // area and lowered the aspect ratio.
  io::Frame f;
  f.grid.nx = f.grid.ny = 240;
  f.grid.h = 0.15;
  f.grid.periodic = true;
  io::CellRecord c;
  c.label = 7;
  const int L = 64;
  c.patch = {80, 90, L, L};
  c.phi.resize(std::size_t(L) * L);
  const double far = -0.998, eps = 0.15;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a) {
      const double x = (a - 31.3) * f.grid.h, y = (b - 32.6) * f.grid.h;
      const double u = x * std::cos(0.4) + y * std::sin(0.4), v = -x * std::sin(0.4) + y * std::cos(0.4);
      const double d = 1.0 - std::hypot(u / 3.2, v / 2.0);  // about the distance inside, in units of 2-3
      c.phi[std::size_t(b) * L + a] = float(far + (1 - far) * 0.5 * (1 + std::tanh(2.5 * d / (std::sqrt(2.0) * eps))));
    }
  f.cells = {c};
  const analysis::CellGeometry g64 = analysis::cell_shape(f.cells[0], f, 0.0).geometry;
  f.cells = {io::reembed_cell(c, 128)};
  ASSERT_EQ(f.cells[0].patch.w, 128);
  const analysis::CellGeometry g128 = analysis::cell_shape(f.cells[0], f, 0.0).geometry;
  EXPECT_NEAR(g64.area, g128.area, 1e-9 * g64.area);
  EXPECT_NEAR(g64.com[0], g128.com[0], 1e-9);
  EXPECT_NEAR(g64.com[1], g128.com[1], 1e-9);
  EXPECT_NEAR(g64.aspect_ratio, g128.aspect_ratio, 1e-9);
  EXPECT_NEAR(g64.aspect_ratio, 1.6, 0.05);  // the ellipse's 3.2 / 2.0
  // The weight: 0 at the far field, 1 inside; a label indicator's is its pixel mask.
  const io::CellWeight w = io::cell_weight(c);
  EXPECT_EQ(w(far), 0.0);
  EXPECT_EQ(w(1.0), 1.0);
  io::CellRecord label = c;
  for (float& p : label.phi) p = p > 0 ? 1.0f : -1.0f;
  const io::CellWeight wl = io::cell_weight(label);
  EXPECT_EQ(wl(-1.0), 0.0);
  EXPECT_EQ(wl(1.0), 1.0);
}
