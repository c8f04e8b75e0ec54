#include "cellfield/solver/initial_conditions.hpp"
#include "terms/area.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "cellfield/io/error.hpp"
#include "cellfield/solver/rng.hpp"
#include "terms/confinement.hpp"

namespace cellfield::solver {

namespace {

// The minimum-image displacement in a periodic lx x ly box.
std::array<double, 2> min_image(double dx, double dy, double lx, double ly) {
  return {dx - lx * std::round(dx / lx), dy - ly * std::round(dy / ly)};
}

double periodic_dist2(double dx, double dy, double lx, double ly) {
  const auto [x, y] = min_image(dx, dy, lx, ly);
  return x * x + y * y;
}

std::vector<Disc> lattice(const SimConfig& c) {
  // Rows of cells, every other row shifted by half a spacing (a triangular
  // lattice when the box aspect allows it), with a uniform jitter.
  const double lx = c.grid.lx(), ly = c.grid.ly();
  const int n = c.n_cells;
  // Pick rows x columns = n with the spacing ratio closest to the triangular
  // lattice's (dx / dy = 2 / sqrt 3), preferring an even number of rows so the
  // shifted rows match across the periodic boundary.
  int nrow = 1, ncol = n;
  double best = 1e300;
  for (int rr = 1; rr <= n; ++rr) {
    const int cc = (n + rr - 1) / rr;
    const double ratio = (lx / cc) / (ly / rr);
    const double score =
        std::abs(std::log(ratio * std::sqrt(3.0) / 2.0)) + (rr % 2 ? 0.05 : 0.0) + (rr * cc != n ? 0.3 : 0.0);
    if (score < best) {
      best = score;
      nrow = rr;
      ncol = cc;
    }
  }
  const double dx = lx / ncol, dy = ly / nrow;
  std::vector<Disc> out;
  std::uint64_t counter = 0;
  for (int r = 0; r < nrow && int(out.size()) < n; ++r) {
    for (int q = 0; q < ncol && int(out.size()) < n; ++q) {
      const double jx = (uniform01(hash3(c.seed, 1001, counter++)) - 0.5) * 2 * c.jitter * dx;
      const double jy = (uniform01(hash3(c.seed, 1001, counter++)) - 0.5) * 2 * c.jitter * dy;
      const double x = (q + 0.5 + 0.5 * (r % 2)) * dx + jx;
      const double y = (r + 0.5) * dy + jy;
      out.push_back({std::fmod(x + lx, lx), std::fmod(y + ly, ly), c.radius});
    }
  }
  // Overlap check: discs may touch, but centres closer than one radius mean the
  // requested packing does not fit this many cells.
  const double spacing = std::min(dx, dy);
  if (spacing < c.radius * 1.2)
    throw Error(
        fmt::format("init.n_cells = {} discs of radius {:.3g} do not fit a {:.3g} x {:.3g} box "
                    "(lattice spacing {:.3g}); lower init.packing or init.n_cells",
                    n, c.radius, lx, ly, spacing));
  return out;
}

std::vector<Disc> random_placement(const SimConfig& c) {
  const double lx = c.grid.lx(), ly = c.grid.ly();
  const double dmin = 2.0 * c.radius * 0.85;  // discs may overlap by 15 % of a diameter
  std::vector<Disc> out;
  std::uint64_t counter = 0;
  const long max_tries = 20000L * c.n_cells;
  for (long t = 0; t < max_tries && int(out.size()) < c.n_cells; ++t) {
    const double x = uniform01(hash3(c.seed, 2002, counter++)) * lx;
    const double y = uniform01(hash3(c.seed, 2002, counter++)) * ly;
    bool ok = true;
    for (const auto& d : out) ok = ok && periodic_dist2(x - d.x, y - d.y, lx, ly) >= dmin * dmin;
    if (ok) out.push_back({x, y, c.radius});
  }
  if (int(out.size()) < c.n_cells)
    throw Error(
        fmt::format("init.method = \"random\": placed only {} of {} cells of radius {:.3g}; "
                    "lower init.packing or use init.method = \"lattice\"",
                    out.size(), c.n_cells, c.radius));
  return out;
}

std::vector<Disc> from_file(const SimConfig& c) {
  std::ifstream in(c.init_file);
  if (!in) throw Error(fmt::format("{}: cannot open (init.file)", c.init_file));
  std::string line;
  std::vector<Disc> out;
  int ix = -1, iy = -1, ir = -1, it = -1, lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cols;
    std::stringstream ss(line);
    std::string tok;
    while (std::getline(ss, tok, ',')) {
      tok.erase(0, tok.find_first_not_of(" \t\r"));
      tok.erase(tok.find_last_not_of(" \t\r") + 1);
      cols.push_back(tok);
    }
    if (ix < 0) {
      for (int k = 0; k < int(cols.size()); ++k) {
        if (cols[k] == "x") ix = k;
        if (cols[k] == "y") iy = k;
        if (cols[k] == "r") ir = k;
        if (cols[k] == "theta") it = k;
      }
      if (ix < 0 || iy < 0) throw Error(fmt::format("{}: header must name columns x and y", c.init_file));
      continue;
    }
    auto num = [&](int k) {
      if (k >= int(cols.size())) throw Error(fmt::format("{}:{}: missing column", c.init_file, lineno));
      try {
        std::size_t pos = 0;
        const double v = std::stod(cols[k], &pos);
        if (pos != cols[k].size() || !std::isfinite(v)) throw std::invalid_argument("nan");
        return v;
      } catch (const std::exception&) {
        throw Error(fmt::format("{}:{}: '{}' is not a finite number", c.init_file, lineno, cols[k]));
      }
    };
    const double r = ir >= 0 ? num(ir) : c.radius;
    if (r <= 0) throw Error(fmt::format("{}:{}: radius must be positive", c.init_file, lineno));
    out.push_back({num(ix), num(iy), r, it >= 0 ? num(it) : std::nan("")});
  }
  if (int(out.size()) != c.n_cells)
    throw Error(fmt::format("{}: holds {} cells but init.n_cells = {}", c.init_file, out.size(), c.n_cells));
  const double margin = 2.0 * 4.0 * std::sqrt(2.0) * c.eps;
  for (const auto& d : out)
    if (2 * d.r + margin > c.patch * c.grid.h)
      throw Error(fmt::format("{}: radius {:.3g} does not fit numerics.patch_size = {}", c.init_file, d.r, c.patch));
  return out;
}

// Inside a confinement the clipped cells are cut at the wall as well: their
// phi = 0 line starts kWallClearance eps inside it, the clearance the disc
// start keeps (docs/numerics.md, "Initial conditions").
constexpr double kWallClearance = 4.0;

// Inside a confinement: disc centres where the wall is at least r + 4 eps away:
// no phi_i > 0 starts outside the wall, and the discs' interfaces start clear
// of the wall's repulsion (w = exp(-d^2/eps^2) < 0.02 within 2 eps of the disc
// edge), which would otherwise kick the first step (1/Co = 250). Lattice: a
// triangular lattice about the confinement's centre with the largest spacing
// (tried in steps of 0.5 %) that holds n_cells such centres; the n_cells centres
// deepest inside are kept (ties by lattice order). Random: random sequential
// placement as in the box, restricted to those centres.
struct WallDistance {
  const std::vector<double>& d;
  const io::Grid& g;
  double at(double x, double y) const {
    const int ix = io::wrap_index(int(std::lround(x / g.h)), g.nx),
              iy = io::wrap_index(int(std::lround(y / g.h)), g.ny);
    return d[std::size_t(iy) * g.nx + ix];
  }
};

std::vector<Disc> confined_lattice(const SimConfig& c, const WallDistance& wd) {
  const double lx = c.grid.lx(), ly = c.grid.ly(), r = c.radius, need = -(r + 4.0 * c.eps);
  double cx = c.confinement.cx, cy = c.confinement.cy;
  if (c.confinement.kind == ConfinementKind::Mask) {  // centroid of the inside
    double sx = 0, sy = 0;
    long n = 0;
    for (int iy = 0; iy < c.grid.ny; ++iy)
      for (int ix = 0; ix < c.grid.nx; ++ix)
        if (wd.d[std::size_t(iy) * c.grid.nx + ix] < 0) {
          sx += ix * c.grid.h;
          sy += iy * c.grid.h;
          ++n;
        }
    cx = sx / n;
    cy = sy / n;
  }
  struct Site {
    double d, x, y;
  };
  for (double a = 2.0 * r * 1.2; a > r * 1.2; a *= 0.995) {
    std::vector<Site> sites;
    const double ay = a * std::sqrt(3.0) / 2.0;
    const int ny = int(ly / ay) + 2, nx = int(lx / a) + 2;
    for (int j = -ny; j <= ny; ++j)
      for (int i = -nx; i <= nx; ++i) {
        const double x = cx + (i + 0.5 * (std::abs(j) % 2)) * a, y = cy + j * ay;
        if (x < 0 || x >= lx || y < 0 || y >= ly) continue;
        const double d = wd.at(x, y);
        if (d <= need) sites.push_back({d, x, y});
      }
    if (int(sites.size()) < c.n_cells) continue;
    std::stable_sort(sites.begin(), sites.end(), [](const Site& p, const Site& q) { return p.d < q.d; });
    std::vector<Disc> out;
    for (int k = 0; k < c.n_cells; ++k) out.push_back({sites[k].x, sites[k].y, r});
    return out;
  }
  throw Error(
      fmt::format("init.n_cells = {} discs of radius {:.3g} do not fit inside the confinement "
                  "(area {:.4g}); lower init.packing or init.n_cells",
                  c.n_cells, r, c.confinement.area));
}

// Lloyd's iteration inside a confinement: each centre moves to the centroid of
// the points nearest to it that the cut cells can cover (those inside the
// wall's clearance; every second grid point in each direction), until no
// centre moves by more than h/100 (at most 100 sweeps). The lattice's
// outer ring then reaches the wall with cells of about the interior's area,
// instead of leaving each outer cell whatever part of the wall's band is
// nearest to it. Deterministic (fixed order, no threads).
void lloyd_relax(std::vector<Disc>& discs, const SimConfig& c, const WallDistance& wd) {
  const io::Grid& g = c.grid;
  const std::size_t n = discs.size();
  std::vector<double> sx(n), sy(n), cnt(n);
  const double clearance = kWallClearance * c.eps;
  for (int sweep = 0; sweep < 100; ++sweep) {
    std::fill(sx.begin(), sx.end(), 0.0);
    std::fill(sy.begin(), sy.end(), 0.0);
    std::fill(cnt.begin(), cnt.end(), 0.0);
    for (int iy = 0; iy < g.ny; iy += 2)
      for (int ix = 0; ix < g.nx; ix += 2) {
        if (wd.d[std::size_t(iy) * g.nx + ix] >= -clearance) continue;  // only what the cells can cover
        const double x = ix * g.h, y = iy * g.h;
        std::size_t best = 0;
        double bd = std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < n; ++i) {
          const double d2 = (discs[i].x - x) * (discs[i].x - x) + (discs[i].y - y) * (discs[i].y - y);
          if (d2 < bd) bd = d2, best = i;
        }
        sx[best] += x;
        sy[best] += y;
        cnt[best] += 1;
      }
    double moved = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (cnt[i] == 0) continue;
      const double nx = sx[i] / cnt[i], ny = sy[i] / cnt[i];
      moved = std::max(moved, std::hypot(nx - discs[i].x, ny - discs[i].y));
      discs[i].x = nx;
      discs[i].y = ny;
    }
    if (moved < 0.01 * g.h) break;
  }
}

std::vector<Disc> confined_random(const SimConfig& c, const WallDistance& wd) {
  const double lx = c.grid.lx(), ly = c.grid.ly(), need = -(c.radius + 4.0 * c.eps);
  const double dmin = 2.0 * c.radius * 0.85;
  std::vector<Disc> out;
  std::uint64_t counter = 0;
  const long max_tries = 20000L * c.n_cells;
  for (long t = 0; t < max_tries && int(out.size()) < c.n_cells; ++t) {
    const double x = uniform01(hash3(c.seed, 2002, counter++)) * lx;
    const double y = uniform01(hash3(c.seed, 2002, counter++)) * ly;
    if (wd.at(x, y) > need) continue;
    bool ok = true;
    for (const auto& d : out) ok = ok && periodic_dist2(x - d.x, y - d.y, lx, ly) >= dmin * dmin;
    if (ok) out.push_back({x, y, c.radius});
  }
  if (int(out.size()) < c.n_cells)
    throw Error(
        fmt::format("init.method = \"random\": placed only {} of {} cells of radius {:.3g} inside the "
                    "confinement; lower init.packing or use init.method = \"lattice\"",
                    out.size(), c.n_cells, c.radius));
  return out;
}

}  // namespace

namespace {

// `wall`: the confinement's signed distance (confinement_distance), empty
// without a confinement or with init.method = file.
std::vector<Disc> placed_discs(const SimConfig& cfg, const std::vector<double>& wall) {
  if (!wall.empty()) {
    const WallDistance wd{wall, cfg.grid};
    if (cfg.init == InitMethod::Random) return confined_random(cfg, wd);
    auto discs = confined_lattice(cfg, wd);
    // Clipped cells fill the inside up to the wall (initial_discs): a relaxed lattice.
    if (cfg.clip_discs) lloyd_relax(discs, cfg, wd);
    return discs;
  }
  switch (cfg.init) {
    case InitMethod::Lattice:
      return lattice(cfg);
    case InitMethod::Random:
      return random_placement(cfg);
    case InitMethod::File:
      return from_file(cfg);
  }
  return {};
}

}  // namespace

namespace {

// The wall's signed distance (negative inside) when the start is cut at a
// confinement's wall, else empty.
std::vector<double> wall_cut_distance(const SimConfig& cfg) {
  if (!cfg.clip_discs || cfg.confinement.kind == ConfinementKind::None) return {};
  return confinement_distance(cfg);
}

double covering_radius_cut(const std::vector<Disc>& discs, const SimConfig& cfg, double target,
                           const std::vector<double>& wall) {
  // A grid point x is covered by the cut cells at radius r when its nearest
  // centre c_i is closer than r and x lies inside c_i's Voronoi cell less
  // gap/2: |x - c_j|^2 - |x - c_i|^2 > gap |c_j - c_i| for every other centre
  // (the profile of make_initial_cells). So each point has a threshold,
  // |x - c_i| or never, and the radius that covers `target` of the box is a
  // quantile of the thresholds. Only centres closer to x than the nearest
  // plus the gap can break the condition; a bucket grid finds them.
  const io::Grid& g = cfg.grid;
  const double lx = g.lx(), ly = g.ly(), gap = cfg.init_gap;
  const int n = int(discs.size());
  if (n == 0) return cfg.radius;
  const double spacing = std::sqrt(lx * ly / n);
  const int bx = std::max(1, int(lx / spacing)), by = std::max(1, int(ly / spacing));
  const double sx = lx / bx, sy = ly / by;
  std::vector<std::vector<int>> bucket(std::size_t(bx) * by);
  auto wrap = [](double v, double l) { return v - l * std::floor(v / l); };
  for (int i = 0; i < n; ++i) {
    const int ix = std::min(bx - 1, int(wrap(discs[i].x, lx) / sx)),
              iy = std::min(by - 1, int(wrap(discs[i].y, ly) / sy));
    bucket[std::size_t(iy) * bx + ix].push_back(i);
  }
  std::vector<double> thr;
  thr.reserve(std::size_t(g.nx) * g.ny);
  std::vector<std::pair<double, int>> near;
  // In a confinement only the points inside the wall count, those within the
  // clearance of it are never covered (the wall cut), and distances are taken
  // without the periodic images (as the cuts of make_initial_cells are).
  const double clearance = kWallClearance * cfg.eps;
  auto dist2 = [&](double dx, double dy) { return wall.empty() ? periodic_dist2(dx, dy, lx, ly) : dx * dx + dy * dy; };
  for (int py = 0; py < g.ny; ++py)
    for (int px = 0; px < g.nx; ++px) {
      if (!wall.empty() && -wall[std::size_t(py) * g.nx + px] <= clearance) continue;
      const double x = px * g.h, y = py * g.h;
      const int cx = std::min(bx - 1, int(x / sx)), cy = std::min(by - 1, int(y / sy));
      near.clear();
      double d1 = std::numeric_limits<double>::infinity();
      for (int k = 0; k <= std::max(bx, by); ++k) {
        // Ring k of buckets around the point's (whole periodic grid once k is large).
        if ((k - 1) * std::min(sx, sy) > d1 + gap) break;
        for (int dy = -k; dy <= k; ++dy)
          for (int dx = -k; dx <= k; ++dx) {
            if (std::max(std::abs(dx), std::abs(dy)) != k) continue;
            if (2 * k + 1 > bx && std::abs(dx) > bx / 2 + 1) continue;
            if (2 * k + 1 > by && std::abs(dy) > by / 2 + 1) continue;
            const auto& b = bucket[std::size_t(((cy + dy) % by + by) % by) * bx + ((cx + dx) % bx + bx) % bx];
            for (int j : b) {
              const double d = std::sqrt(dist2(discs[j].x - x, discs[j].y - y));
              near.push_back({d, j});
              d1 = std::min(d1, d);
            }
          }
      }
      std::sort(near.begin(), near.end());
      near.erase(std::unique(near.begin(), near.end()), near.end());
      const int i = near.front().second;
      const double di = near.front().first;
      bool inside = true;
      for (std::size_t q = 1; q < near.size() && near[q].first < di + gap; ++q) {
        const int j = near[q].second;
        const double dij = std::sqrt(dist2(discs[j].x - discs[i].x, discs[j].y - discs[i].y));
        if (near[q].first * near[q].first - di * di <= gap * dij) inside = false;
      }
      if (inside) thr.push_back(di);
    }
  const double free_points = wall.empty()
                                 ? double(g.nx) * g.ny
                                 : double(std::count_if(wall.begin(), wall.end(), [](double d) { return d < 0; }));
  const std::size_t k = std::size_t(std::llround(target * free_points));
  if (thr.empty()) return cfg.radius;
  if (k == 0) return cfg.radius;
  if (k > thr.size()) {
    // More than the cut cells can cover (their gaps): each fills its cell.
    return *std::max_element(thr.begin(), thr.end()) + g.h;
  }
  std::nth_element(thr.begin(), thr.begin() + (k - 1), thr.end());
  // Just above the k-th threshold: exactly k points are then closer than r.
  return thr[k - 1] + 1e-9 * g.h;
}

}  // namespace

double covering_radius(const std::vector<Disc>& discs, const SimConfig& cfg, double target) {
  return covering_radius_cut(discs, cfg, target, wall_cut_distance(cfg));
}

std::vector<Disc> initial_discs(const SimConfig& cfg) {
  // The wall's distance field, computed once for the placement and the radius.
  const std::vector<double> wall = cfg.confinement.kind != ConfinementKind::None && cfg.init != InitMethod::File
                                       ? confinement_distance(cfg)
                                       : std::vector<double>{};
  std::vector<Disc> discs = placed_discs(cfg, wall);
  // init.packing_target = covered: the common radius that makes the cut cells
  // cover init.packing of the box (of a confinement's inside: the cells are
  // then cut at the wall too), never below the discs' radius and never beyond
  // what the patch holds (docs/numerics.md, "Initial conditions").
  if (cfg.clip_discs && cfg.packing_covered && cfg.radius_from_packing && cfg.init != InitMethod::File) {
    const double margin = 2.0 * 4.0 * std::sqrt(2.0) * cfg.eps;
    const double largest = 0.5 * (cfg.patch * cfg.grid.h - margin);
    const double r =
        std::clamp(covering_radius_cut(discs, cfg, cfg.packing, wall), cfg.radius, std::max(cfg.radius, largest));
    for (auto& d : discs) d.r = r;
  }
  return discs;
}

namespace {

// A bisector that cuts a disc: unit vector toward the other centre and half
// the centre distance.
struct Cut {
  double ux, uy, half;
};

// The tanh profile of min(r - |x - c|, (distance to each cut) - gap/2) on a
// patch centred on the disc; no cuts gives the plain disc.
CellState profile_cell(const Disc& d, const SimConfig& cfg, const std::vector<Cut>& cuts,
                       const std::vector<double>& wall = {}) {
  const int L = cfg.patch;
  const double h = cfg.grid.h;
  const int ox = int(std::lround(d.x / h)) - L / 2, oy = int(std::lround(d.y / h)) - L / 2;
  CellState s;
  s.patch = CellPatch(L, ox, oy);
  s.theta = d.theta;
  const double k = 1.0 / (std::sqrt(2.0) * cfg.eps), clearance = kWallClearance * cfg.eps;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a) {
      const double rx = (ox + a) * h - d.x, ry = (oy + b) * h - d.y;
      double dist = d.r - std::sqrt(rx * rx + ry * ry);
      // Signed distance to a bisector: half the centre distance minus the
      // projection on the direction to the other centre.
      for (const Cut& c : cuts) dist = std::min(dist, c.half - (rx * c.ux + ry * c.uy) - 0.5 * cfg.init_gap);
      if (!wall.empty()) {
        // The confinement lies in the box: a patch point beyond the box's edge
        // (it would wrap to the far side) is outside it.
        const int gx = ox + a, gy = oy + b;
        const bool in_box = gx >= 0 && gx < cfg.grid.nx && gy >= 0 && gy < cfg.grid.ny;
        dist = std::min(dist, in_box ? -wall[std::size_t(gy) * cfg.grid.nx + gx] - clearance : -d.r);
      }
      s.patch.phi[b * L + a] = std::tanh(dist * k);
    }
  return s;
}

}  // namespace

CellState make_disc_cell(const Disc& d, const SimConfig& cfg) { return profile_cell(d, cfg, {}); }

std::vector<CellState> make_initial_cells(const std::vector<Disc>& discs, const SimConfig& cfg,
                                          const std::function<bool(int)>& keep) {
  std::vector<CellState> cells;
  cells.reserve(discs.size());
  const double lx = cfg.grid.lx(), ly = cfg.grid.ly();
  const std::vector<double> wall = wall_cut_distance(cfg);
  for (std::size_t i = 0; i < discs.size(); ++i) {
    if (keep && !keep(int(i))) continue;
    const Disc& d = discs[i];
    // Other centres (minimum image relative to this one) whose bisector can cut the disc.
    std::vector<Cut> cuts;
    for (std::size_t j = 0; cfg.clip_discs && j < discs.size(); ++j) {
      if (j == i) continue;
      std::array<double, 2> r{discs[j].x - d.x, discs[j].y - d.y};
      if (cfg.grid.periodic && wall.empty()) r = min_image(r[0], r[1], lx, ly);
      const double dx = r[0], dy = r[1], dist = std::hypot(dx, dy);
      if (dist <= 0.0 || dist / 2 > d.r + cfg.init_gap) continue;
      cuts.push_back({dx / dist, dy / dist, dist / 2});
    }
    cells.push_back(profile_cell(d, cfg, cuts, wall));
    cells.back().id = int(i);
    // init.area_target = disc: the area constraint's target is the uncut disc's
    // smooth area, the packing's share of the box (docs/models.md, "Area");
    // otherwise it is set from the cell as created.
    if (cfg.area_target_disc && !cuts.empty())
      cells.back().area0 = smooth_area(profile_cell(d, cfg, {}).patch.phi, cfg.grid.h);
  }
  return cells;
}

}  // namespace cellfield::solver
