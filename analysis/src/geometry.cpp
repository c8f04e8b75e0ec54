#include "cellfield/analysis/geometry.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace cellfield::analysis {

namespace {

// Patch values with a virtual ring of "outside" around the patch.
struct PaddedPatch {
  const io::CellRecord& c;
  float operator()(int a, int b) const {
    if (a < 0 || b < 0 || a >= c.patch.w || b >= c.patch.h) return -1.0f;
    return c.at(a, b);
  }
};

// Edge ids on the padded lattice (a, b in [-1, w] x [-1, h]): horizontal edge
// (a,b)-(a+1,b) and vertical edge (a,b)-(a,b+1).
struct EdgeIndex {
  int W, H;
  int hor(int a, int b) const { return 2 * ((b + 1) * W + (a + 1)); }
  int ver(int a, int b) const { return 2 * ((b + 1) * W + (a + 1)) + 1; }
};

// The crossing on the edge from grid point p (value vp) to q (value vq).
struct Crossing {
  double a, b;    // patch coordinates of the phi = 0 point
  double ia, ib;  // the inside end point
};

Crossing crossing(int pa, int pb, float vp, int qa, int qb, float vq) {
  const double t = double(vp) / (double(vp) - double(vq));
  Crossing c;
  c.a = pa + t * (qa - pa);
  c.b = pb + t * (qb - pb);
  if (vp > 0) {
    c.ia = pa;
    c.ib = pb;
  } else {
    c.ia = qa;
    c.ib = qb;
  }
  return c;
}

struct MarchResult {
  std::vector<std::pair<int, int>> segments;  // (from edge, to edge)
  std::vector<int> edge_of_point;             // crossed edges, in discovery order
  std::vector<Crossing> points;               // same order
  std::vector<int> point_index;               // edge id -> index in points (or -1)
};

MarchResult march(const io::CellRecord& cell) {
  const PaddedPatch v{cell};
  const int w = cell.patch.w, h = cell.patch.h;
  const EdgeIndex E{w + 2, h + 2};
  MarchResult r;
  r.point_index.assign(std::size_t(2 * (w + 2) * (h + 2)), -1);
  auto point = [&](int id, int pa, int pb, int qa, int qb) {
    if (r.point_index[id] < 0) {
      r.point_index[id] = int(r.points.size());
      r.points.push_back(crossing(pa, pb, v(pa, pb), qa, qb, v(qa, qb)));
      r.edge_of_point.push_back(id);
    }
  };
  for (int b = -1; b < h; ++b) {
    for (int a = -1; a < w; ++a) {
      // Corners counter-clockwise (x right, y up): c0=(a,b) c1=(a+1,b) c2=(a+1,b+1) c3=(a,b+1).
      const float val[4] = {v(a, b), v(a + 1, b), v(a + 1, b + 1), v(a, b + 1)};
      const bool in[4] = {val[0] > 0, val[1] > 0, val[2] > 0, val[3] > 0};
      if (in[0] == in[1] && in[1] == in[2] && in[2] == in[3]) continue;
      const int ca[4] = {a, a + 1, a + 1, a}, cb[4] = {b, b, b + 1, b + 1};
      const int eid[4] = {E.hor(a, b), E.ver(a + 1, b), E.hor(a, b + 1), E.ver(a, b)};
      // Edge k joins corner k and k+1; "entry" = outside -> inside going CCW.
      int entry[2], exit_[2], ne = 0, nx = 0;
      for (int k = 0; k < 4; ++k) {
        const int k1 = (k + 1) % 4;
        if (in[k] == in[k1]) continue;
        point(eid[k], ca[k], cb[k], ca[k1], cb[k1]);
        if (!in[k])
          entry[ne++] = k;
        else
          exit_[nx++] = k;
      }
      if (ne == 1) {
        r.segments.emplace_back(eid[entry[0]], eid[exit_[0]]);
      } else {
        // Saddle: the centre decides whether the two inside corners connect.
        const bool centre_in = (val[0] + val[1] + val[2] + val[3]) > 0;
        // Separate inside corners: each entry pairs with the next exit going CCW.
        // Joined: each entry pairs with the previous exit.
        for (int s = 0; s < 2; ++s) {
          const int e = entry[s];
          const int want = centre_in ? (e + 3) % 4 : (e + 1) % 4;
          r.segments.emplace_back(eid[e], eid[want]);
        }
      }
    }
  }
  return r;
}

}  // namespace

Vec2 displacement(const Vec2& a, const Vec2& b, const io::Grid& g) {
  Vec2 d{b[0] - a[0], b[1] - a[1]};
  if (g.periodic) {
    d[0] -= g.lx() * std::round(d[0] / g.lx());
    d[1] -= g.ly() * std::round(d[1] / g.ly());
  }
  return d;
}

std::vector<Contour> cell_contours(const io::CellRecord& cell, const io::Grid& grid) {
  const MarchResult m = march(cell);
  std::vector<int> next(m.point_index.size(), -1);
  for (const auto& [from, to] : m.segments) next[from] = to;
  std::vector<char> done(m.point_index.size(), 0);
  std::vector<Contour> out;
  for (int start : m.edge_of_point) {
    if (done[start] || next[start] < 0) continue;
    Contour c;
    int e = start;
    while (e >= 0 && !done[e]) {
      done[e] = 1;
      const Crossing& p = m.points[m.point_index[e]];
      c.push_back({(cell.patch.ox + p.a) * grid.h, (cell.patch.oy + p.b) * grid.h});
      e = next[e];
    }
    out.push_back(std::move(c));
  }
  return out;
}

CellShape cell_shape(const io::CellRecord& cell, const io::Frame& frame, double border_margin) {
  const io::Grid& g = frame.grid;
  const double h = g.h;
  CellShape out;
  CellGeometry& geo = out.geometry;
  geo.label = cell.label;
  const int w = cell.patch.w, ph = cell.patch.h;

  // Moments of phit in patch coordinates (unwrapped, so periodic cells are whole).
  double m0 = 0, mx = 0, my = 0, mxx = 0, mxy = 0, myy = 0, s11 = 0, s12 = 0;
  const int margin_px = int(std::ceil(border_margin / h - 1e-9));
  bool border = false;
  const io::CellWeight weight = io::cell_weight(cell);
  for (int b = 0; b < ph; ++b) {
    for (int a = 0; a < w; ++a) {
      const double phi = cell.at(a, b);
      const double wt = weight(phi);
      if (wt > 0) {
        m0 += wt;
        mx += wt * a;
        my += wt * b;
        mxx += wt * double(a) * a;
        mxy += wt * double(a) * b;
        myy += wt * double(b) * b;
      }
      // Shape tensor from central differences (one-sided at the patch edge,
      // where phi is already at its outside value).
      const double fx = (a > 0 && a + 1 < w) ? (cell.at(a + 1, b) - cell.at(a - 1, b)) / (2 * h) : 0;
      const double fy = (b > 0 && b + 1 < ph) ? (cell.at(a, b + 1) - cell.at(a, b - 1)) / (2 * h) : 0;
      s11 += 0.5 * (fy * fy - fx * fx);
      s12 += -fx * fy;
      if (phi > 0 && !border) {
        if (!g.periodic) {
          const int x = cell.patch.ox + a, y = cell.patch.oy + b;
          if (x < margin_px || y < margin_px || x >= g.nx - margin_px || y >= g.ny - margin_px) border = true;
        }
        if (!border && !frame.allowed.empty()) {
          // A wall within the margin (at least the 4-neighbours) flags the cell.
          const int r = std::max(1, margin_px);
          for (int db = -r; db <= r && !border; ++db)
            for (int da = -r; da <= r && !border; ++da) {
              int x = cell.patch.ox + a + da, y = cell.patch.oy + b + db;
              if (g.periodic) {
                x = io::wrap_index(x, g.nx);
                y = io::wrap_index(y, g.ny);
              } else if (x < 0 || y < 0 || x >= g.nx || y >= g.ny) {
                continue;
              }
              if (!frame.allowed[std::size_t(y) * g.nx + x]) border = true;
            }
        }
      }
    }
  }
  geo.on_border = border;
  geo.area = m0 * h * h;
  geo.shape = {s11 * h * h, s12 * h * h};
  if (m0 > 0) {
    const double ca = mx / m0, cb = my / m0;
    geo.com_unwrapped = {(cell.patch.ox + ca) * h, (cell.patch.oy + cb) * h};
    geo.com = geo.com_unwrapped;
    if (g.periodic) {
      geo.com[0] -= g.lx() * std::floor(geo.com[0] / g.lx());
      geo.com[1] -= g.ly() * std::floor(geo.com[1] / g.ly());
    }
    // Each pixel is a square of side h: its own second moment h^2/12 keeps a
    // one-pixel-wide cell at a finite aspect ratio.
    const double cxx = (mxx / m0 - ca * ca + 1.0 / 12) * h * h;
    const double cxy = (mxy / m0 - ca * cb) * h * h;
    const double cyy = (myy / m0 - cb * cb + 1.0 / 12) * h * h;
    geo.moment = {cxx, cxy, cyy};
    Eigen::Matrix2d M;
    M << cxx, cxy, cxy, cyy;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es;
    es.computeDirect(M);  // closed form for 2 x 2
    const double lmin = std::max(es.eigenvalues()(0), 1e-300), lmax = es.eigenvalues()(1);
    geo.aspect_ratio = std::sqrt(lmax / lmin);
    const Eigen::Vector2d e = es.eigenvectors().col(1);
    double ang = std::atan2(e(1), e(0));
    if (ang <= -M_PI / 2) ang += M_PI;
    if (ang > M_PI / 2) ang -= M_PI;
    geo.orientation = ang;
  }

  // Contours, perimeter and triangulation samples from one marching pass.
  const MarchResult m = march(cell);
  std::vector<int> next(m.point_index.size(), -1);
  for (const auto& [from, to] : m.segments) next[from] = to;
  double perim = 0;
  for (const auto& [from, to] : m.segments) {
    const Crossing& p = m.points[m.point_index[from]];
    const Crossing& q = m.points[m.point_index[to]];
    perim += std::hypot(p.a - q.a, p.b - q.b);
  }
  geo.perimeter = perim * h;
  {
    std::vector<char> done(m.point_index.size(), 0);
    for (int start : m.edge_of_point) {
      if (done[start] || next[start] < 0) continue;
      Contour c;
      std::vector<int> idx;
      for (int e = start; e >= 0 && !done[e]; e = next[e]) {
        done[e] = 1;
        const Crossing& p = m.points[m.point_index[e]];
        c.push_back({(cell.patch.ox + p.a) * h, (cell.patch.oy + p.b) * h});
        idx.push_back(m.point_index[e]);
      }
      out.contours.push_back(std::move(c));
      out.contour_samples.push_back(std::move(idx));
    }
  }
  constexpr double kShift = 0.25;  // pixels
  out.samples.reserve(m.points.size());
  out.crossings.reserve(m.points.size());
  out.inside_points.reserve(m.points.size());
  auto wrap = [&](Vec2 q) {
    if (g.periodic) {
      q[0] -= g.lx() * std::floor(q[0] / g.lx());
      q[1] -= g.ly() * std::floor(q[1] / g.ly());
      if (q[0] >= g.lx()) q[0] = 0;  // floor rounding at the upper edge
      if (q[1] >= g.ly()) q[1] = 0;
    }
    return q;
  };
  for (const Crossing& p : m.points) {
    const double da = p.ia - p.a, db = p.ib - p.b;
    const double len = std::hypot(da, db);
    const double s = len > 0 ? std::min(kShift, len) / len : 0.0;
    out.samples.push_back(wrap({(cell.patch.ox + p.a + s * da) * h, (cell.patch.oy + p.b + s * db) * h}));
    out.crossings.push_back(wrap({(cell.patch.ox + p.a) * h, (cell.patch.oy + p.b) * h}));
    out.inside_points.push_back(wrap({(cell.patch.ox + p.ia) * h, (cell.patch.oy + p.ib) * h}));
  }
  out.binary = std::all_of(cell.phi.begin(), cell.phi.end(), [](float v) { return v == 1.0f || v == -1.0f; });
  return out;
}

double boundary_gap(const CellShape& a, std::size_t i, const CellShape& b, std::size_t j, const io::Grid& g) {
  if (a.binary && b.binary) {
    const Vec2 d = displacement(a.inside_points[i], b.inside_points[j], g);
    const double dx = std::max(0.0, std::abs(d[0]) - g.h), dy = std::max(0.0, std::abs(d[1]) - g.h);
    return std::hypot(dx, dy);
  }
  const Vec2 d = displacement(a.crossings[i], b.crossings[j], g);
  return std::hypot(d[0], d[1]);
}

std::vector<CellShape> frame_shapes(const io::Frame& frame, double border_margin) {
  std::vector<CellShape> out(frame.cells.size());
  // Each iteration writes only its own slot: the result does not depend on the
  // number of threads.
#pragma omp parallel for schedule(dynamic, 4)
  for (long i = 0; i < long(frame.cells.size()); ++i)
    out[std::size_t(i)] = cell_shape(frame.cells[std::size_t(i)], frame, border_margin);
  return out;
}

}  // namespace cellfield::analysis
