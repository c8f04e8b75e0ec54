#include "cellfield/analysis/velocity_field.hpp"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "cellfield/io/error.hpp"

namespace cellfield::analysis {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb>;
using Delaunay = CGAL::Delaunay_triangulation_2<K, Tds>;
using Point = K::Point_2;

int best_stride(int n, int want) {
  // Largest divisor of n not above `want`.
  for (int s = std::max(1, want); s > 1; --s)
    if (n % s == 0) return s;
  return 1;
}
}  // namespace

io::Grid sampling_grid(const io::Grid& g, double spacing) {
  int s = std::max(1, int(std::lround(spacing / g.h)));
  io::Grid out = g;
  if (g.periodic) {
    s = std::min(best_stride(g.nx, s), best_stride(g.ny, s));
    while (g.nx % s || g.ny % s) --s;
    out.nx = g.nx / s;
    out.ny = g.ny / s;
  } else {
    out.nx = (g.nx - 1) / s + 1;
    out.ny = (g.ny - 1) / s + 1;
  }
  out.h = g.h * s;
  return out;
}

VectorField interpolate_velocity(const io::Grid& fg, const io::Grid& sg, const std::vector<Vec2>& centres,
                                 const std::vector<Vec2>& vel, const std::vector<unsigned char>& allowed) {
  if (centres.size() != vel.size())
    throw Error("interpolate_velocity: one velocity per centre expected", ExitCode::internal);
  VectorField out;
  out.grid = sg;
  const std::size_t n = std::size_t(sg.size());
  out.vx.assign(n, io::kNaN);
  out.vy.assign(n, io::kNaN);
  std::vector<std::pair<Point, int>> pts;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    if (!std::isfinite(vel[i][0]) || !std::isfinite(vel[i][1]) || !std::isfinite(centres[i][0])) continue;
    Vec2 c = centres[i];
    if (fg.periodic) {
      c[0] -= fg.lx() * std::floor(c[0] / fg.lx());
      c[1] -= fg.ly() * std::floor(c[1] / fg.ly());
    }
    pts.emplace_back(Point(c[0], c[1]), int(i));
  }
  if (pts.size() < 3) return out;
  if (fg.periodic) {
    // Images within a halo of a quarter box (at least enough for the triangles
    // that cover the box edges when cells are many).
    const double lx = fg.lx(), ly = fg.ly();
    const double hx = 0.35 * lx, hy = 0.35 * ly;
    const std::size_t n0 = pts.size();
    for (std::size_t i = 0; i < n0; ++i) {
      const double x = pts[i].first.x(), y = pts[i].first.y();
      const int sx = x < hx ? 1 : (x > lx - hx ? -1 : 0);
      const int sy = y < hy ? 1 : (y > ly - hy ? -1 : 0);
      if (sx) pts.emplace_back(Point(x + sx * lx, y), pts[i].second);
      if (sy) pts.emplace_back(Point(x, y + sy * ly), pts[i].second);
      if (sx && sy) pts.emplace_back(Point(x + sx * lx, y + sy * ly), pts[i].second);
    }
  }
  Delaunay dt;
  dt.insert(pts.begin(), pts.end());
  if (dt.dimension() < 2) return out;
  const int stride = int(std::lround(sg.h / fg.h));
  Delaunay::Face_handle hint;
  for (int iy = 0; iy < sg.ny; ++iy) {
    // Serpentine order keeps the locate hint close.
    for (int jx = 0; jx < sg.nx; ++jx) {
      const int ix = (iy % 2) ? sg.nx - 1 - jx : jx;
      const std::size_t k = std::size_t(iy) * sg.nx + ix;
      if (!allowed.empty() && !allowed[std::size_t(iy * stride) * fg.nx + std::size_t(ix * stride)]) continue;
      const Point p(ix * sg.h, iy * sg.h);
      Delaunay::Locate_type lt;
      int li;
      const Delaunay::Face_handle f = dt.locate(p, lt, li, hint);
      if (lt == Delaunay::OUTSIDE_CONVEX_HULL || lt == Delaunay::OUTSIDE_AFFINE_HULL || dt.is_infinite(f)) continue;
      hint = f;
      const Point a = f->vertex(0)->point(), b = f->vertex(1)->point(), c = f->vertex(2)->point();
      const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
      if (det == 0) continue;
      const double l1 = ((p.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (p.y() - a.y())) / det;
      const double l2 = ((b.x() - a.x()) * (p.y() - a.y()) - (p.x() - a.x()) * (b.y() - a.y())) / det;
      const double l0 = 1 - l1 - l2;
      const Vec2& va = vel[std::size_t(f->vertex(0)->info())];
      const Vec2& vb = vel[std::size_t(f->vertex(1)->info())];
      const Vec2& vc = vel[std::size_t(f->vertex(2)->info())];
      out.vx[k] = l0 * va[0] + l1 * vb[0] + l2 * vc[0];
      out.vy[k] = l0 * va[1] + l1 * vb[1] + l2 * vc[1];
    }
  }
  return out;
}

namespace {
// Central difference of f along x (dir 0) or y (dir 1) at (ix, iy).
double central(const std::vector<double>& f, const io::Grid& g, int ix, int iy, int dir) {
  int ax = ix, ay = iy, bx = ix, by = iy;
  (dir == 0 ? ax : ay) -= 1;
  (dir == 0 ? bx : by) += 1;
  if (g.periodic) {
    ax = io::wrap_index(ax, g.nx), bx = io::wrap_index(bx, g.nx);
    ay = io::wrap_index(ay, g.ny), by = io::wrap_index(by, g.ny);
  } else if (ax < 0 || ay < 0 || bx >= g.nx || by >= g.ny) {
    return io::kNaN;
  }
  return (f[std::size_t(by) * g.nx + bx] - f[std::size_t(ay) * g.nx + ax]) / (2 * g.h);
}
}  // namespace

std::vector<double> vorticity(const VectorField& v) {
  const io::Grid& g = v.grid;
  std::vector<double> w(std::size_t(g.size()), io::kNaN);
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix)
      w[std::size_t(iy) * g.nx + ix] = central(v.vy, g, ix, iy, 0) - central(v.vx, g, ix, iy, 1);
  return w;
}

StrainRate strain_rate(const VectorField& v) {
  const io::Grid& g = v.grid;
  StrainRate e;
  e.grid = g;
  const std::size_t n = std::size_t(g.size());
  e.exx.assign(n, io::kNaN);
  e.exy.assign(n, io::kNaN);
  e.eyy.assign(n, io::kNaN);
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix) {
      const std::size_t k = std::size_t(iy) * g.nx + ix;
      e.exx[k] = central(v.vx, g, ix, iy, 0);
      e.eyy[k] = central(v.vy, g, ix, iy, 1);
      e.exy[k] = 0.5 * (central(v.vx, g, ix, iy, 1) + central(v.vy, g, ix, iy, 0));
    }
  return e;
}

}  // namespace cellfield::analysis
