// The whole pipeline of `cellfield analyze cells` from files on disk.
#include <gtest/gtest.h>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/io/flood_fill.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"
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
