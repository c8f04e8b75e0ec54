#pragma once
// Constructed inputs with known answers, shared by the analysis tests and the
// benchmark. Everything here is built from geometry, not from analysis output.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "cellfield/io/frame.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"
#include "cellfield/io/trajectory.hpp"

namespace cellfield::synth {

// Sites of a hexagonal lattice with spacing a filling [0, nx) x [0, ny) plus one
// ring outside, so that every pixel's nearest site is a true lattice site.
inline std::vector<std::array<double, 2>> hex_sites(int nx, int ny, double a, double x0 = 0, double y0 = 0) {
  std::vector<std::array<double, 2>> s;
  const double dy = a * std::sqrt(3.0) / 2;
  for (int r = -2; r * dy < ny + 2 * a; ++r)
    for (int c = -2; c * a < nx + 2 * a; ++c) s.push_back({x0 + c * a + (r % 2 != 0 ? a / 2 : 0), y0 + r * dy});
  return s;
}

// Sites of a (nearly) hexagonal lattice commensurate with a periodic box of
// nx x ny grid points: ncols x nrows sites, nrows even, odd rows shifted by half
// a column. Only sites inside the box (one per cell).
inline std::vector<std::array<double, 2>> periodic_hex_sites(int ncols, int nrows, double nx, double ny, double x0 = 0,
                                                             double y0 = 0) {
  std::vector<std::array<double, 2>> s;
  const double ax = nx / ncols, ay = ny / nrows;
  for (int r = 0; r < nrows; ++r)
    for (int c = 0; c < ncols; ++c) {
      double x = x0 + (c + (r % 2 ? 0.5 : 0.0)) * ax, y = y0 + (r + 0.5) * ay;
      s.push_back({std::fmod(x + nx, nx), std::fmod(y + ny, ny)});
    }
  return s;
}

// Voronoi label image of `sites` (label = site index + 1). Pixels closer than
// gap/2 to the bisector of their two nearest sites become 0, leaving a gap of
// `gap` pixels between cells.
inline io::LabelImage voronoi_labels(int nx, int ny, const std::vector<std::array<double, 2>>& sites, double gap = 0) {
  io::LabelImage img;
  img.nx = nx;
  img.ny = ny;
  img.labels.assign(std::size_t(nx) * ny, 0);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      double d1 = std::numeric_limits<double>::max(), d2 = d1;
      int i1 = -1, i2 = -1;
      for (int i = 0; i < int(sites.size()); ++i) {
        const double d = std::hypot(x - sites[i][0], y - sites[i][1]);
        if (d < d1) {
          d2 = d1, i2 = i1;
          d1 = d, i1 = i;
        } else if (d < d2) {
          d2 = d, i2 = i;
        }
      }
      const double sep = std::hypot(sites[i1][0] - sites[i2][0], sites[i1][1] - sites[i2][1]);
      const double to_bisector = (d2 * d2 - d1 * d1) / (2 * sep);
      if (gap > 0 && to_bisector < gap / 2) continue;
      img.labels[std::size_t(y) * nx + x] = std::uint32_t(i1 + 1);
    }
  return img;
}

// n x m square cells of side `side` pixels separated by `gap` zero pixels,
// starting at pixel `offset`.
inline io::LabelImage square_grid(int n, int m, int side, int gap, int offset = 0) {
  io::LabelImage img;
  img.nx = 2 * offset + n * side + (n - 1) * gap;
  img.ny = 2 * offset + m * side + (m - 1) * gap;
  img.labels.assign(std::size_t(img.nx) * img.ny, 0);
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i)
      for (int y = 0; y < side; ++y)
        for (int x = 0; x < side; ++x) {
          const int px = offset + i * (side + gap) + x, py = offset + j * (side + gap) + y;
          img.labels[std::size_t(py) * img.nx + px] = std::uint32_t(j * n + i + 1);
        }
  return img;
}

// `rows` rows of `w` x `hgt` pixel bricks, `cols` bricks wide, every second row
// shifted right by `shift` pixels (its first brick a sliver of `shift` pixels,
// its last cut at the image edge). Between two rows the three-fold junctions
// come in pairs `shift` pixels apart: four-fold junctions split by a short membrane.
inline io::LabelImage brick_wall(int cols, int rows, int w, int hgt, int shift) {
  io::LabelImage img;
  img.nx = cols * w;
  img.ny = rows * hgt;
  img.labels.assign(std::size_t(img.nx) * img.ny, 0);
  for (int y = 0; y < img.ny; ++y) {
    const int r = y / hgt;
    const int s = (r % 2) ? shift : 0;
    for (int x = 0; x < img.nx; ++x) {
      const int k = (x + w - s) / w;  // 0 = the sliver of a shifted row
      img.labels[std::size_t(y) * img.nx + x] = std::uint32_t(r * (cols + 1) + k + 1);
    }
  }
  return img;
}

// A periodic simulation-like frame: cell i has a smooth tanh phase field
// phi = tanh((r_cell - dist to its Voronoi boundary ...)): here simply
// phi = tanh(d / eps) with d the signed distance to the bisector of the nearest
// other site (positive inside), on a patch around each site (unwrapped origin).
inline io::Frame periodic_voronoi_frame(int nx, int ny, const std::vector<std::array<double, 2>>& sites, double h,
                                        double eps, int patch_half, double gap = 0) {
  io::Frame f;
  f.grid = {nx, ny, h, true};
  f.source = "constructed periodic frame";
  const double lx = nx, ly = ny;  // in grid points
  for (int i = 0; i < int(sites.size()); ++i) {
    io::CellRecord c;
    c.label = i;
    const int cx = int(std::floor(sites[i][0])), cy = int(std::floor(sites[i][1]));
    c.patch = {cx - patch_half, cy - patch_half, 2 * patch_half + 1, 2 * patch_half + 1};
    c.phi.resize(std::size_t(c.patch.w) * c.patch.h);
    for (int b = 0; b < c.patch.h; ++b)
      for (int a = 0; a < c.patch.w; ++a) {
        const double x = c.patch.ox + a, y = c.patch.oy + b;  // unwrapped grid coordinates
        // Signed distance to the Voronoi boundary of site i (min over other sites,
        // periodic images included).
        double dmin = std::numeric_limits<double>::max();
        const double di2 = (x - sites[i][0]) * (x - sites[i][0]) + (y - sites[i][1]) * (y - sites[i][1]);
        for (int j = 0; j < int(sites.size()); ++j)
          for (int ix = -1; ix <= 1; ++ix)
            for (int iy = -1; iy <= 1; ++iy) {
              if (j == i && ix == 0 && iy == 0) continue;
              const double sx = sites[j][0] + ix * lx, sy = sites[j][1] + iy * ly;
              const double sep = std::hypot(sx - sites[i][0], sy - sites[i][1]);
              const double dj2 = (x - sx) * (x - sx) + (y - sy) * (y - sy);
              dmin = std::min(dmin, (dj2 - di2) / (2 * sep));
            }
        c.phi[std::size_t(b) * c.patch.w + a] = float(std::tanh((dmin - gap / 2) / eps));
      }
    f.cells.push_back(std::move(c));
  }
  return f;
}

// The trajectory layout of such frames: n_cells patches of 2 patch_half + 1
// points on a periodic nx x ny grid of spacing h, no activity model of their
// own ("random").
inline io::TrajectoryLayout periodic_layout(int nx, int ny, double h, int n_cells, int patch_half) {
  io::TrajectoryLayout layout;
  layout.grid = {nx, ny, h, true};
  layout.n_cells = n_cells;
  layout.patch_size = 2 * patch_half + 1;
  layout.model = "random";
  return layout;
}

// Frames held in memory, as a FrameSource.
class VectorSource final : public io::FrameSource {
 public:
  VectorSource(std::vector<io::Frame> frames, bool simulation) : frames_(std::move(frames)), simulation_(simulation) {}
  int n_frames() const override { return int(frames_.size()); }
  io::Frame read(int k) const override { return frames_.at(std::size_t(k)); }
  bool is_simulation() const override { return simulation_; }
  std::string description() const override { return "frames in memory"; }

 private:
  std::vector<io::Frame> frames_;
  bool simulation_;
};

// A periodic lattice translated by `shift` grid points per frame.
inline std::vector<io::Frame> translated_lattice_movie(int n_frames, int nx, int ny, int cols, int rows, double h,
                                                       double eps, int patch_half, double shift, double dt) {
  std::vector<io::Frame> out;
  for (int k = 0; k < n_frames; ++k) {
    const auto sites = periodic_hex_sites(cols, rows, nx, ny, 2.5 + k * shift, 1.5 + 0.3 * k);
    io::Frame f = periodic_voronoi_frame(nx, ny, sites, h, eps, patch_half);
    f.index = k;
    f.time = k * dt;
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace cellfield::synth
