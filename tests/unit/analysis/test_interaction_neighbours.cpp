// Neighbours as the model defines them: the tiling and interaction relations of
// the cell analysis (docs/analysis.md) on constructed phase fields with known answers,
// written as cellfield trajectories (with the run's physics.eps) through io.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/analysis/interaction.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/params.hpp"
#include "cellfield/io/trajectory.hpp"
#include "temp_dir.hpp"

using namespace cellfield;

namespace {

constexpr double kEps = 0.15;  // interface width of the constructed fields (length units)
constexpr double kH = 0.15;    // grid spacing

using Sites = std::vector<std::array<double, 2>>;

// Cell i: phi = tanh((d_i - gap/2) / (sqrt 2 eps)), d_i the signed distance
// (positive inside) to the boundary of site i's periodic Voronoi cell, on a
// square patch of 2 half + 1 points around the site. Physical coordinates.
io::Frame voronoi_frame(int nx, int ny, const Sites& sites, int half, double gap) {
  io::Frame f;
  f.grid = {nx, ny, kH, true};
  f.source = "constructed tiling";
  const double lx = nx * kH, ly = ny * kH;
  for (int i = 0; i < int(sites.size()); ++i) {
    io::CellRecord c;
    c.label = i;
    const int cx = int(std::lround(sites[i][0] / kH)), cy = int(std::lround(sites[i][1] / kH));
    c.patch = {cx - half, cy - half, 2 * half + 1, 2 * half + 1};
    c.phi.resize(std::size_t(c.patch.w) * c.patch.h);
    // The other sites (periodic images included) whose bisector can be the
    // nearest one anywhere on the patch: within 3 patch diagonals.
    const double reach = 3 * std::sqrt(2.0) * (half + 1) * kH;
    std::vector<std::array<double, 2>> others;
    for (int j = 0; j < int(sites.size()); ++j)
      for (int ix = -1; ix <= 1; ++ix)
        for (int iy = -1; iy <= 1; ++iy) {
          if (j == i && ix == 0 && iy == 0) continue;
          const double sx = sites[j][0] + ix * lx, sy = sites[j][1] + iy * ly;
          if (std::hypot(sx - sites[i][0], sy - sites[i][1]) < reach) others.push_back({sx, sy});
        }
    for (int b = 0; b < c.patch.h; ++b)
      for (int a = 0; a < c.patch.w; ++a) {
        const double x = (c.patch.ox + a) * kH, y = (c.patch.oy + b) * kH;
        const double di2 = (x - sites[i][0]) * (x - sites[i][0]) + (y - sites[i][1]) * (y - sites[i][1]);
        double d = std::numeric_limits<double>::max();
        for (const auto& o : others) {
          const double sep = std::hypot(o[0] - sites[i][0], o[1] - sites[i][1]);
          const double dj2 = (x - o[0]) * (x - o[0]) + (y - o[1]) * (y - o[1]);
          d = std::min(d, (dj2 - di2) / (2 * sep));
        }
        c.phi[std::size_t(b) * c.patch.w + a] = float(std::tanh((d - gap / 2) / (std::sqrt(2.0) * kEps)));
      }
    f.cells.push_back(std::move(c));
  }
  return f;
}

// A hexagonal lattice of ncols x nrows sites (nrows even) in a periodic box of
// nx x ny points: spacing nx h / ncols along x, rows ny h / nrows apart.
Sites hex_sites(int ncols, int nrows, int nx, int ny, double x0, double y0) {
  Sites s;
  const double ax = nx * kH / ncols, ay = ny * kH / nrows;
  for (int r = 0; r < nrows; ++r)
    for (int c = 0; c < ncols; ++c) s.push_back({x0 + (c + (r % 2 ? 0.5 : 0.0)) * ax, y0 + (r + 0.5) * ay});
  return s;
}

io::Params run_params(double eps) {
  io::ParamRegistry reg;
  reg.real("physics.eps", 0.15, 0, 10, "length", "interface width");
  return io::Params(reg, {{"physics.eps", eps}}, "test");
}

// Writes `frames` as a trajectory with physics.eps = eps and analyses it.
analysis::CellAnalysisResult analyse_as_trajectory(const std::vector<io::Frame>& frames,
                                                   const analysis::CellAnalysisOptions& opts = {}, double eps = kEps) {
  synth::TempDir tmp;
  const std::string path = tmp.file("run.h5");
  {
    io::TrajectoryLayout layout;
    layout.grid = frames.at(0).grid;
    layout.n_cells = int(frames[0].cells.size());
    layout.patch_size = frames[0].cells[0].patch.w;
    layout.model = "random";
    io::TrajectoryWriter w(path, layout, run_params(eps));
    for (std::size_t k = 0; k < frames.size(); ++k) {
      io::Frame f = frames[k];
      f.index = int(k);
      f.time = 0.1 * double(k);
      w.append(f);
    }
    w.close();
  }
  const auto src = io::open_frame_source(path);
  EXPECT_TRUE(src->is_simulation());
  return analysis::analyze_cells(*src, opts);
}

// 8 x 8 cells of a hexagonal lattice with spacing 7.2 (area 44.9) in a
// 57.6 x 49.95 box (384 x 333 points; rows 6.24 apart instead of 6.235).
constexpr int kCols = 8, kRows = 8, kNx = 384, kNy = 333, kHalf = 34;

std::vector<io::Frame> hex_frames(double gap) {
  std::vector<io::Frame> frames;
  // Two frames at different offsets: cells across the periodic boundary.
  frames.push_back(voronoi_frame(kNx, kNy, hex_sites(kCols, kRows, kNx, kNy, 1.3, 0.7), kHalf, gap));
  frames.push_back(voronoi_frame(kNx, kNy, hex_sites(kCols, kRows, kNx, kNy, 4.9, 3.1), kHalf, gap));
  return frames;
}

}  // namespace

TEST(FlatContact, AgreesWithAnIndependentQuadrature) {
  // Trapezoid sum in physical units of B(tanh(-x/(sqrt2 eps))) w(tanh((x-g)/(sqrt2 eps)))
  // with w written as the Gaussian of the distance, exp(-(x-g)^2/eps^2).
  for (double g_eps : {0.0, 0.7, 1.5, 2.5, -1.0}) {
    const double eps = 0.37, g = g_eps * eps, dx = eps / 2000;
    double sum = 0;
    for (double x = -20 * eps; x <= 20 * eps + g; x += dx) {
      const double p = std::tanh(-x / (std::sqrt(2.0) * eps));
      sum += 3 / (std::sqrt(2.0) * eps) * 0.25 * (p * p - 1) * (p * p - 1) *
             std::exp(-(x - g) * (x - g) / (eps * eps)) * dx;
    }
    EXPECT_NEAR(analysis::flat_contact_interaction(g_eps), sum, 1e-7) << "gap/eps " << g_eps;
  }
  EXPECT_NEAR(analysis::flat_contact_interaction(0), 0.674327, 1e-6);
  // The range is where the ratio equals the fraction.
  for (double f : {0.05, 0.15, 0.5, 0.9}) {
    const double r = analysis::interaction_range(f);
    EXPECT_NEAR(analysis::flat_contact_interaction(r) / analysis::flat_contact_interaction(0), f, 1e-9);
  }
  EXPECT_NEAR(analysis::interaction_range(0.15), 2.051, 0.001);
  EXPECT_NEAR(analysis::interaction_range(0.01), 3.31, 0.01);
  EXPECT_THROW(analysis::interaction_range(1.0), Error);
}

TEST(PairInteraction, StripesGiveTheFlatContactPerUnitLength) {
  // Two stripes filling a periodic box: two flat contacts of length Ly each.
  const int nx = 120, ny = 40;
  for (double g_eps : {0.0, 1.0, 2.0}) {
    io::Frame f;
    f.grid = {nx, ny, 0.05, true};
    const double lx = nx * 0.05, ly = ny * 0.05, gap = g_eps * kEps;
    for (int c = 0; c < 2; ++c) {
      io::CellRecord cell;
      cell.label = c;
      cell.patch = {c * 17, 0, nx, ny};  // any origin: the whole periodic box
      cell.phi.resize(std::size_t(nx) * ny);
      for (int b = 0; b < ny; ++b)
        for (int a = 0; a < nx; ++a) {
          double x = std::fmod((cell.patch.ox + a) * 0.05, lx);
          // Cell 0 holds [gap/2, lx/2 - gap/2), cell 1 the other half.
          const double x0 = c == 0 ? 0.0 : lx / 2;
          double u = std::fmod(x - x0 + lx, lx);               // position from the stripe's start
          const double d = std::min(u, lx / 2 - u) - gap / 2;  // inside: distance to the nearer edge
          const double dist = u < lx / 2 ? d : -std::min(u - lx / 2, lx - u) - gap / 2;
          cell.phi[std::size_t(b) * nx + a] = float(std::tanh(dist / (std::sqrt(2.0) * kEps)));
        }
      f.cells.push_back(std::move(cell));
    }
    const auto pairs = analysis::pair_interactions(f, kEps);
    ASSERT_EQ(pairs.size(), 1u);
    EXPECT_NEAR(pairs[0].value / (2 * ly * analysis::flat_contact_interaction(g_eps)), 1.0, 2e-3)
        << "gap/eps " << g_eps;
  }
}

analysis::CellAnalysisOptions with_relation(analysis::NeighbourRelation r) {
  analysis::CellAnalysisOptions o;
  o.topology.relation = r;
  return o;
}

TEST(InteractionNeighbours, RelaxedHexagonalTilingGivesSixNeighboursAndTwoVerticesPerCell) {
  // The default for trajectories (the tiling relation) and the interaction relation.
  for (const auto& [opts, name] :
       {std::pair{analysis::CellAnalysisOptions{}, "tiling"},
        std::pair{with_relation(analysis::NeighbourRelation::interaction), "interaction"}}) {
    const auto res = analyse_as_trajectory(hex_frames(0.0), opts);
    const auto& s = res.summary;
    EXPECT_EQ(s["neighbour_relation"], name);
    EXPECT_DOUBLE_EQ(s["min_interaction"].get<double>(), analysis::kDefaultMinInteraction);
    const double range = analysis::interaction_range(analysis::kDefaultMinInteraction) * kEps;
    if (std::string(name) == "tiling") {
      EXPECT_NEAR(s["reach"].get<double>(), range, 1e-12);
      EXPECT_NEAR(s["max_gap"].get<double>(), 2 * kH, 1e-12);  // the membrane relation's, on the label map
    } else {
      EXPECT_TRUE(s["reach"].is_null());
      EXPECT_NEAR(s["max_gap"].get<double>(), range, 1e-12);
    }
    EXPECT_EQ(s["n_cells_used"], 2 * kCols * kRows);
    EXPECT_EQ(s["P_q"]["6"], 1.0) << name;
    for (std::size_t r = 0; r < res.cells.n_rows(); ++r) EXPECT_EQ(res.cells.number(r, "q"), 6);
    // Two three-fold vertices per cell and frame, no rosette.
    EXPECT_EQ(s["n_vertices"], 2 * 2 * kCols * kRows) << name;
    EXPECT_EQ(s["n_rosettes"], 0);
    for (std::size_t r = 0; r < res.vertices.n_rows(); ++r) EXPECT_EQ(res.vertices.number(r, "degree"), 3);
  }
}

TEST(TilingNeighbours, GapsWithinAndBeyondTwiceTheReach) {
  // Each cell's region reaches 3.31 eps beyond its zero level set, so a gap of
  // 4.5 eps (beyond the interaction range) is bridged and one of 12 eps is not:
  // the regions' pixel centres are then 5.4 eps = 0.81 apart, their pixel
  // squares about 0.66, beyond the label map's membrane gap of 2.5 grid
  // spacings (0.375). (At 10 eps the squares come within it across the
  // diagonal sides of the hexagons.)
  const auto close = analyse_as_trajectory(hex_frames(4.5 * kEps));
  EXPECT_EQ(close.summary["neighbour_relation"], "tiling");
  EXPECT_EQ(close.summary["P_q"]["6"], 1.0);
  EXPECT_EQ(close.summary["n_vertices"], 2 * 2 * kCols * kRows);
  EXPECT_EQ(close.summary["n_rosettes"], 0);
  const auto apart = analyse_as_trajectory(hex_frames(12.0 * kEps));
  EXPECT_EQ(apart.summary["P_q"]["0"], 1.0);
  EXPECT_EQ(apart.summary["n_vertices"], 0);
  // A reach of 5.5 eps bridges the 12-eps gap.
  analysis::CellAnalysisOptions wide;
  wide.topology.reach = 5.5 * kEps;
  const auto bridged = analyse_as_trajectory(hex_frames(12.0 * kEps), wide);
  EXPECT_DOUBLE_EQ(bridged.summary["reach"].get<double>(), 5.5 * kEps);
  EXPECT_EQ(bridged.summary["P_q"]["6"], 1.0);
}

TEST(TilingNeighbours, LabelMapTakesTheLargestFieldWithinTheReach) {
  // Two discs of radius 1 at (3, 3) and (6, 3), a gap of 1 between their zero
  // level sets along y = 3, each on a patch 2 beyond its centre (phi there
  // -0.9998). With phi_min = tanh(-0.2 / (sqrt 2 eps)) only points within 0.2
  // of a zero level set are labelled; with phi_min = -0.9995 (0.88 outside)
  // the whole gap is, split in its middle.
  io::Frame f;
  f.grid = {90, 60, 0.1, false};
  const std::array<double, 2> cx{3.0, 6.0};
  for (int c = 0; c < 2; ++c) {
    io::CellRecord cell;
    cell.label = 10 + c;
    cell.patch = {int(std::lround(cx[c] / 0.1)) - 20, 10, 41, 41};
    cell.phi.resize(41 * 41);
    for (int b = 0; b < 41; ++b)
      for (int a = 0; a < 41; ++a) {
        const double r = std::hypot((cell.patch.ox + a) * 0.1 - cx[c], (cell.patch.oy + b) * 0.1 - 3.0);
        cell.phi[std::size_t(b) * 41 + a] = float(std::tanh((1.0 - r) / (std::sqrt(2.0) * kEps)));
      }
    f.cells.push_back(std::move(cell));
  }
  const auto near = analysis::tiling_labels(f, std::tanh(-0.2 / (std::sqrt(2.0) * kEps)));
  const auto all = analysis::tiling_labels(f, -0.9995);
  int n_checked = 0;
  for (int a = 20; a <= 70; ++a) {  // x = 2 to 7, within both discs' reach
    const double x = a * 0.1;
    const std::size_t k = std::size_t(30) * 90 + std::size_t(a);  // the row y = 3
    if (std::abs(x - 4.2) > 0.05 && std::abs(x - 4.8) > 0.05) {
      EXPECT_EQ(near[k], x < 4.2 ? 0 : (x > 4.8 ? 1 : -1)) << "x = " << x;
      ++n_checked;
    }
    if (std::abs(x - 4.5) > 0.05) EXPECT_EQ(all[k], x < 4.5 ? 0 : 1) << "x = " << x;
  }
  EXPECT_GT(n_checked, 40);
  // Outside both patches nothing is labelled; a threshold below the
  // patches' far field is refused.
  EXPECT_EQ(all[std::size_t(5) * 90 + 5], -1);
  EXPECT_THROW(analysis::tiling_labels(f, -0.99999), InputError);
  // A piece of cell 0's patch above the threshold but away from the cell (a
  // 3 x 3 blob at phi = -0.5 in its corner, above phi_min = -0.74 and no other
  // cell there) is not the cell's; a point of the cell's own region is.
  for (int b = 1; b <= 3; ++b)
    for (int a = 1; a <= 3; ++a) f.cells[0].phi[std::size_t(b) * 41 + a] = -0.5f;
  const auto blob = analysis::tiling_labels(f, std::tanh(-0.2 / (std::sqrt(2.0) * kEps)));
  const std::size_t corner = std::size_t(f.cells[0].patch.oy + 2) * 90 + std::size_t(f.cells[0].patch.ox + 2);
  EXPECT_EQ(blob[corner], -1);
  EXPECT_EQ(blob[std::size_t(30) * 90 + 30], 0);
  EXPECT_EQ(blob, near);  // nothing else changes
  // A cell that reaches its patch's edge along part of it (a tenth of the
  // ring above the threshold) keeps a far field below it and is accepted.
  for (int b = 0; b < 16; ++b) f.cells[1].phi[std::size_t(b) * 41 + 40] = 0.5f;
  EXPECT_NO_THROW(analysis::tiling_labels(f, std::tanh(-0.2 / (std::sqrt(2.0) * kEps))));
}

TEST(InteractionNeighbours, GapsWithinAndBeyondTheInteractionRange) {
  // A gap of 3 eps keeps 2.1 % of a touching contact's interaction per length
  // (above the default 1 % along the cells' whole sides); one of 4.5 eps keeps 0.045 %.
  const auto interaction = with_relation(analysis::NeighbourRelation::interaction);
  const auto close = analyse_as_trajectory(hex_frames(3.0 * kEps), interaction);
  EXPECT_EQ(close.summary["P_q"]["6"], 1.0);
  EXPECT_EQ(close.summary["n_vertices"], 2 * 2 * kCols * kRows);
  EXPECT_EQ(close.summary["n_rosettes"], 0);
  const auto apart = analyse_as_trajectory(hex_frames(4.5 * kEps), interaction);
  EXPECT_EQ(apart.summary["P_q"]["0"], 1.0);
  EXPECT_EQ(apart.summary["n_vertices"], 0);
  // The old relation, kept by name, bridges the same gap of 0.675 at --max-gap 0.7.
  analysis::CellAnalysisOptions membrane;
  membrane.topology.relation = analysis::NeighbourRelation::membrane;
  membrane.topology.max_gap = 0.7;
  const auto old = analyse_as_trajectory(hex_frames(4.5 * kEps), membrane);
  EXPECT_EQ(old.summary["neighbour_relation"], "membrane");
  EXPECT_EQ(old.summary["P_q"]["6"], 1.0);
  EXPECT_TRUE(old.summary["min_interaction"].is_null());
}

TEST(InteractionNeighbours, CellsFarApartAreNoNeighbours) {
  // Two discs of radius 3, centres 10 apart (a gap of 27 eps), patches that overlap.
  io::Frame f;
  f.grid = {200, 160, kH, true};
  const std::array<std::array<double, 2>, 2> centres{{{10.0, 9.0}, {20.0, 9.0}}};
  for (int c = 0; c < 2; ++c) {
    io::CellRecord cell;
    cell.label = c;
    const int half = 60;
    cell.patch = {int(centres[c][0] / kH) - half, int(centres[c][1] / kH) - half, 2 * half + 1, 2 * half + 1};
    cell.phi.resize(std::size_t(cell.patch.w) * cell.patch.h);
    for (int b = 0; b < cell.patch.h; ++b)
      for (int a = 0; a < cell.patch.w; ++a) {
        const double r = std::hypot((cell.patch.ox + a) * kH - centres[c][0], (cell.patch.oy + b) * kH - centres[c][1]);
        cell.phi[std::size_t(b) * cell.patch.w + a] = float(std::tanh((3.0 - r) / (std::sqrt(2.0) * kEps)));
      }
    f.cells.push_back(std::move(cell));
  }
  const auto pairs = analysis::pair_interactions(f, kEps);
  ASSERT_EQ(pairs.size(), 1u);  // the patches overlap, so the pair is measured
  EXPECT_LT(pairs[0].value, 1e-12);
  for (const auto& opts : {analysis::CellAnalysisOptions{}, with_relation(analysis::NeighbourRelation::interaction)}) {
    const auto res = analyse_as_trajectory({f}, opts);
    EXPECT_EQ(res.summary["neighbour_relation"], opts.topology.relation == analysis::NeighbourRelation::interaction
                                                     ? "interaction"
                                                     : "tiling");
    EXPECT_EQ(res.summary["P_q"]["0"], 1.0);
    EXPECT_EQ(res.summary["n_vertices"], 0);
  }
}

TEST(InteractionNeighbours, FourFoldJunctionsAreRosettesWithoutDiagonalNeighbours) {
  // A square tiling (side 6) with gaps of 2 eps between the sides: the corners
  // of diagonal cells are 2.8 eps apart and interact far less than 1 % of a
  // flat contact along a hexagon side of the cells' area (3.72).
  Sites sites;
  const int n = 6, nx = 240;  // 36 length units
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) sites.push_back({(c + 0.5) * 6.0 + 0.31, (r + 0.5) * 6.0 + 0.17});
  const auto interaction = with_relation(analysis::NeighbourRelation::interaction);
  const auto res = analyse_as_trajectory({voronoi_frame(nx, nx, sites, 30, 2 * kEps)}, interaction);
  EXPECT_EQ(res.summary["P_q"]["4"], 1.0);
  EXPECT_EQ(res.summary["n_vertices"], n * n);
  EXPECT_EQ(res.summary["rosette_ratio"], 1.0);
  // Touching squares: the diagonal pair's corner contact interacts as 2.4 eps
  // (0.37) of flat contact, above 1 % of a side (0.037), below 15 % (0.56).
  const auto touching = analyse_as_trajectory({voronoi_frame(nx, nx, sites, 30, 0.0)}, interaction);
  EXPECT_EQ(touching.summary["P_q"]["8"], 1.0);
  analysis::CellAnalysisOptions strict = interaction;
  strict.topology.min_interaction = 0.15;
  const auto touching_strict = analyse_as_trajectory({voronoi_frame(nx, nx, sites, 30, 0.0)}, strict);
  EXPECT_EQ(touching_strict.summary["P_q"]["4"], 1.0);
  EXPECT_EQ(touching_strict.summary["n_vertices"], n * n);
  EXPECT_EQ(touching_strict.summary["rosette_ratio"], 1.0);
}

TEST(InteractionNeighbours, ImagesKeepTheMembraneRelationAndTheInteractionNeedsEps) {
  io::Frame f = voronoi_frame(kNx, kNy, hex_sites(kCols, kRows, kNx, kNy, 1.3, 0.7), kHalf, 0.0);
  analysis::CellAnalysisOptions opts;  // auto, and the frame has no physics.eps
  const auto fa = analysis::analyze_frame(f, opts);
  EXPECT_EQ(fa.topology.options.relation, analysis::NeighbourRelation::membrane);
  opts.topology.relation = analysis::NeighbourRelation::interaction;
  EXPECT_THROW(analysis::analyze_frame(f, opts), InputError);
  // With the run's eps an explicit --max-gap selects the membrane relation under auto.
  f.parameters["physics.eps"] = kEps;
  analysis::CellAnalysisOptions gap;
  gap.topology.max_gap = 0.3;
  EXPECT_EQ(analysis::analyze_frame(f, gap).topology.options.relation, analysis::NeighbourRelation::membrane);
  EXPECT_EQ(analysis::analyze_frame(f, {}).topology.options.relation, analysis::NeighbourRelation::tiling);
  // Without eps the tiling relation is refused like the interaction relation.
  f.parameters.clear();
  opts.topology.relation = analysis::NeighbourRelation::tiling;
  EXPECT_THROW(analysis::analyze_frame(f, opts), InputError);
  // --reach belongs to the tiling relation only.
  f.parameters["physics.eps"] = kEps;
  analysis::CellAnalysisOptions stray = with_relation(analysis::NeighbourRelation::membrane);
  stray.topology.reach = 0.5;
  EXPECT_THROW(analysis::analyze_frame(f, stray), Error);
}

TEST(TilingNeighbours, AReachBeyondTheFarFieldIsRefused) {
  // One cell's far field raised to -0.97, above the default threshold
  // tanh(-3.31 / sqrt 2) = -0.981: its region would take in the whole patch.
  // (A cell that only comes close to its patch's edge is accepted: the check
  // is on the median of the outer ring, the far field the trajectory stores.)
  io::Frame f = voronoi_frame(kNx, kNy, hex_sites(kCols, kRows, kNx, kNy, 1.3, 0.7), kHalf, 0.0);
  f.parameters["physics.eps"] = kEps;
  EXPECT_NO_THROW(analysis::analyze_frame(f, {}));
  for (float& v : f.cells[5].phi) v = std::max(v, -0.97f);
  try {
    analysis::analyze_frame(f, {});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cell 5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--reach"), std::string::npos) << e.what();
  }
  // A smaller reach (threshold -0.9 > -0.97) is accepted.
  analysis::CellAnalysisOptions small;
  small.topology.reach = std::atanh(0.9) * std::sqrt(2.0) * kEps;
  EXPECT_NO_THROW(analysis::analyze_frame(f, small));
}

namespace {

// A 40 x 40 grid (h = 1) of four quadrant cells, each on a patch of the whole
// grid, with a 6 x 6 void at the centre where the four meet.
io::Frame quadrant_frame(bool periodic) {
  io::Frame f;
  f.grid = {40, 40, 1.0, periodic};
  for (int c = 0; c < 4; ++c) {
    io::CellRecord cell;
    cell.label = c;
    cell.patch = {0, 0, 40, 40};
    cell.phi.assign(40 * 40, -1.0f);
    f.cells.push_back(std::move(cell));
  }
  return f;
}

int quadrant(int x, int y) { return (x >= 20 ? 1 : 0) + (y >= 20 ? 2 : 0); }

std::vector<int> quadrant_labels(int void_lo, int void_hi) {
  std::vector<int> label(40 * 40);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      const bool in_void = x >= void_lo && x <= void_hi && y >= void_lo && y <= void_hi;
      label[std::size_t(y) * 40 + x] = in_void ? -1 : quadrant(x, y);
    }
  return label;
}

// Sets phi = -1 for every cell where the three nearest sites (periodic images
// included) are within `delta` of each other in distance: a void about each
// Voronoi vertex of the tiling.
void carve_junctions(io::Frame& f, const Sites& sites, double delta) {
  const double lx = f.grid.lx(), ly = f.grid.ly();
  for (io::CellRecord& c : f.cells)
    for (int b = 0; b < c.patch.h; ++b)
      for (int a = 0; a < c.patch.w; ++a) {
        const double x = (c.patch.ox + a) * kH, y = (c.patch.oy + b) * kH;
        std::vector<double> d;
        for (const auto& s : sites) {
          double best = std::numeric_limits<double>::max();
          for (int ix = -1; ix <= 1; ++ix)
            for (int iy = -1; iy <= 1; ++iy)
              best = std::min(best, std::hypot(x - s[0] - ix * lx, y - s[1] - iy * ly));
          d.push_back(best);
        }
        std::partial_sort(d.begin(), d.begin() + 3, d.end());
        if (d[2] - d[0] < delta) c.phi[std::size_t(b) * c.patch.w + a] = -1.0f;
      }
}

}  // namespace

TEST(TilingVoids, AnEnclosedVoidGoesToTheNearestCells) {
  // Breadth-first from the void's rim: each point of the 6 x 6 void (17-22)
  // goes to the quadrant it lies in (its nearest cell), so the map becomes
  // the four quadrants exactly.
  for (bool periodic : {true, false}) {
    const io::Frame f = quadrant_frame(periodic);
    std::vector<int> label = quadrant_labels(17, 22);
    EXPECT_EQ(analysis::fill_tiling_voids(label, f, 36), 1);
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 40; ++x) ASSERT_EQ(label[std::size_t(y) * 40 + x], quadrant(x, y)) << x << "," << y;
    // A void of more points than allowed is kept, and so is none at 0.
    std::vector<int> big = quadrant_labels(17, 22);
    EXPECT_EQ(analysis::fill_tiling_voids(big, f, 35), 0);
    EXPECT_EQ(big, quadrant_labels(17, 22));
    EXPECT_EQ(analysis::fill_tiling_voids(big, f, 0), 0);
  }
}

TEST(TilingVoids, VoidsAtAWallOrAnOpenEdgeOrBeyondAPatchAreKept) {
  // A void with a forbidden point (a confinement wall) is a gap at the wall.
  io::Frame walled = quadrant_frame(true);
  walled.allowed.assign(40 * 40, 1);
  walled.allowed[std::size_t(19) * 40 + 19] = 0;
  std::vector<int> label = quadrant_labels(17, 22);
  EXPECT_EQ(analysis::fill_tiling_voids(label, walled, 1000), 0);
  // On a bounded grid a void at the edge (x = 38, 39, 0, 1 across y = 17..22,
  // where the four cells meet across the wrap) is open; on a periodic grid the
  // same points are enclosed and go to the quadrants again.
  auto at_edge = [](int x, int y) { return (x <= 1 || x >= 38) && y >= 17 && y <= 22; };
  std::vector<int> edge(40 * 40);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) edge[std::size_t(y) * 40 + x] = at_edge(x, y) ? -1 : quadrant(x, y);
  std::vector<int> open = edge;
  EXPECT_EQ(analysis::fill_tiling_voids(open, quadrant_frame(false), 1000), 0);
  std::vector<int> wrapped = edge;
  EXPECT_EQ(analysis::fill_tiling_voids(wrapped, quadrant_frame(true), 1000), 1);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) EXPECT_EQ(wrapped[std::size_t(y) * 40 + x], quadrant(x, y)) << x << "," << y;
  // A point outside the nearest cell's patch goes to a cell whose patch holds it.
  io::Frame small = quadrant_frame(true);
  small.cells[0].patch = {0, 0, 19, 19};  // holds x, y <= 18 only
  small.cells[0].phi.assign(19 * 19, -1.0f);
  std::vector<int> part = quadrant_labels(17, 22);
  EXPECT_EQ(analysis::fill_tiling_voids(part, small, 36), 1);
  EXPECT_EQ(part[std::size_t(17) * 40 + 17], 0);
  EXPECT_EQ(part[std::size_t(18) * 40 + 18], 0);
  const int far = part[std::size_t(19) * 40 + 19];
  EXPECT_TRUE(far == 1 || far == 2) << far;
}

TEST(TilingVoids, JunctionVoidsBecomeVerticesOfTheTiling) {
  // The relaxed hexagonal tiling with a gap of 4.5 eps along the membranes
  // (bridged by the default reach) and a void of about 0.3 length units
  // around every three-cell junction: the cells still meet pairwise, but
  // the junctions are no vertices unless the voids are shared out.
  std::vector<io::Frame> frames = hex_frames(4.5 * kEps);
  carve_junctions(frames[0], hex_sites(kCols, kRows, kNx, kNy, 1.3, 0.7), 0.6);
  carve_junctions(frames[1], hex_sites(kCols, kRows, kNx, kNy, 4.9, 3.1), 0.6);
  analysis::CellAnalysisOptions keep;
  keep.topology.max_void = 0;
  const auto kept = analyse_as_trajectory(frames, keep);
  EXPECT_LT(kept.summary["n_vertices"].get<int>(), 2 * 2 * kCols * kRows / 2);
  const auto filled = analyse_as_trajectory(frames);
  const auto& s = filled.summary;
  // The default: kDefaultMaxVoid of the last frame's mean cell area.
  double area = 0;
  int n = 0;
  for (std::size_t r = 0; r < filled.cells.n_rows(); ++r)
    if (filled.cells.number(r, "frame") == 1) area += filled.cells.number(r, "area"), ++n;
  EXPECT_NEAR(s["max_void"].get<double>(), analysis::kDefaultMaxVoid * area / n, 1e-9);
  EXPECT_EQ(s["P_q"]["6"], 1.0);
  EXPECT_EQ(s["n_vertices"], 2 * 2 * kCols * kRows);
  EXPECT_EQ(s["n_rosettes"], 0);
}
