#include "cellfield/analysis/topology.hpp"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <unordered_map>

#include <fmt/format.h>

#include "cellfield/analysis/interaction.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/io/flood_fill.hpp"
#include "cellfield/io/trajectory.hpp"
#include "choice.hpp"

namespace cellfield::analysis {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;  // index into the sample list
using Tds = CGAL::Triangulation_data_structure_2<Vb>;
using Delaunay = CGAL::Delaunay_triangulation_2<K, Tds>;
using Point = K::Point_2;

struct DisjointSets {
  std::vector<int> parent;
  explicit DisjointSets(int n) : parent(std::size_t(n)) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);  // smallest index is the root: deterministic
  }
};

// A Delaunay triangle joining three cells (at its centroid).
struct JunctionCandidate {
  Vec2 p;
  int cells[3];
};

// The vertices of a frame: single-linkage clusters of the junction candidates
// within merge_length (minimum-image distances on periodic grids), each at the
// mean of its candidates, sorted by (y, x).
std::vector<Vertex> cluster_junctions(const std::vector<JunctionCandidate>& cand, double merge_length,
                                      const io::Grid& g) {
  // Bucket grid of side merge_length.
  std::vector<Vertex> vertices;
  const int nc = int(cand.size());
  DisjointSets ds(nc);
  const double bs = merge_length;
  const double ml2 = merge_length * merge_length;
  const long nbx = std::max(1L, long(std::floor(g.lx() / bs))), nby = std::max(1L, long(std::floor(g.ly() / bs)));
  auto bucket_of = [&](const Vec2& p, long* bx, long* by) {
    *bx = long(std::floor(p[0] / bs));
    *by = long(std::floor(p[1] / bs));
    if (g.periodic) {
      *bx = ((*bx % nbx) + nbx) % nbx;
      *by = ((*by % nby) + nby) % nby;
    }
  };
  std::unordered_map<long long, std::vector<int>> buckets;
  auto key = [](long bx, long by) { return (static_cast<long long>(bx) << 32) ^ (by & 0xffffffffLL); };
  for (int i = 0; i < nc; ++i) {
    long bx, by;
    bucket_of(cand[std::size_t(i)].p, &bx, &by);
    buckets[key(bx, by)].push_back(i);
  }
  for (int i = 0; i < nc; ++i) {
    long bx, by;
    bucket_of(cand[std::size_t(i)].p, &bx, &by);
    for (long dy = -1; dy <= 1; ++dy)
      for (long dx = -1; dx <= 1; ++dx) {
        long qx = bx + dx, qy = by + dy;
        if (g.periodic) {
          qx = ((qx % nbx) + nbx) % nbx;
          qy = ((qy % nby) + nby) % nby;
        }
        const auto it = buckets.find(key(qx, qy));
        if (it == buckets.end()) continue;
        for (int j : it->second) {
          if (j <= i) continue;
          const Vec2 d = displacement(cand[std::size_t(i)].p, cand[std::size_t(j)].p, g);
          if (d[0] * d[0] + d[1] * d[1] <= ml2) ds.unite(i, j);
        }
      }
  }
  std::map<int, std::vector<int>> clusters;  // root -> members, ordered by root
  for (int i = 0; i < nc; ++i) clusters[ds.find(i)].push_back(i);
  for (const auto& [root, members] : clusters) {
    Vertex v;
    const Vec2 ref = cand[std::size_t(root)].p;
    Vec2 sum{0, 0};
    for (int m : members) {
      const Vec2 d = displacement(ref, cand[std::size_t(m)].p, g);
      sum[0] += d[0];
      sum[1] += d[1];
      v.cells.insert(v.cells.end(), cand[std::size_t(m)].cells, cand[std::size_t(m)].cells + 3);
    }
    v.position = {ref[0] + sum[0] / members.size(), ref[1] + sum[1] / members.size()};
    if (g.periodic) {
      v.position[0] -= g.lx() * std::floor(v.position[0] / g.lx());
      v.position[1] -= g.ly() * std::floor(v.position[1] / g.ly());
    }
    std::sort(v.cells.begin(), v.cells.end());
    v.cells.erase(std::unique(v.cells.begin(), v.cells.end()), v.cells.end());
    vertices.push_back(std::move(v));
  }
  std::sort(vertices.begin(), vertices.end(), [](const Vertex& a, const Vertex& b) {
    return a.position[1] != b.position[1] ? a.position[1] < b.position[1] : a.position[0] < b.position[0];
  });
  return vertices;
}

}  // namespace

NeighbourRelation parse_neighbour_relation(const std::string& name) {
  return detail::parse_choice<NeighbourRelation>(name, "neighbour relation",
                                                 {{"auto", NeighbourRelation::automatic},
                                                  {"interaction", NeighbourRelation::interaction},
                                                  {"membrane", NeighbourRelation::membrane},
                                                  {"tiling", NeighbourRelation::tiling}});
}

const char* to_string(NeighbourRelation r) {
  switch (r) {
    case NeighbourRelation::automatic:
      return "auto";
    case NeighbourRelation::interaction:
      return "interaction";
    case NeighbourRelation::membrane:
      return "membrane";
    case NeighbourRelation::tiling:
      return "tiling";
  }
  return "?";
}

TopologyOptions TopologyOptions::resolved(const io::Frame& frame) const {
  TopologyOptions o = *this;
  const auto it = frame.parameters.find("physics.eps");
  const bool has_eps = it != frame.parameters.end() && it->second > 0 && std::isfinite(it->second);
  if (o.relation == NeighbourRelation::automatic)
    o.relation = has_eps && std::isnan(o.max_gap) && std::isnan(o.min_contact) ? NeighbourRelation::tiling
                                                                               : NeighbourRelation::membrane;
  if (!std::isnan(o.max_void) && o.relation != NeighbourRelation::tiling)
    throw Error(fmt::format("--max-void {} applies to the tiling neighbour relation only (the relation here is {})",
                            o.max_void, to_string(o.relation)));
  if (!std::isnan(o.max_void) && !(o.max_void >= 0 && std::isfinite(o.max_void)))
    throw Error(fmt::format("max_void {} must be a non-negative area", o.max_void));
  if (!std::isnan(o.reach) && o.relation != NeighbourRelation::tiling)
    throw Error(fmt::format("--reach {} applies to the tiling neighbour relation only (the relation here is {})", o.reach,
                            to_string(o.relation)));
  const bool by_fields = o.relation == NeighbourRelation::interaction || o.relation == NeighbourRelation::tiling;
  if (by_fields) {
    if (!has_eps)
      throw InputError(
          fmt::format("'{}' frame {}: the {} neighbour relation needs the run's physics.eps (a cellfield "
                      "trajectory); this input has none (use --neighbours membrane)",
                      frame.source, frame.index, to_string(o.relation)));
    o.eps = it->second;
    if (std::isnan(o.min_interaction)) o.min_interaction = kDefaultMinInteraction;
    if (!(o.min_interaction > 0 && o.min_interaction < 1))
      throw Error(fmt::format("min_interaction {} must lie strictly between 0 and 1", o.min_interaction));
  }
  if (o.relation == NeighbourRelation::interaction) {
    if (std::isnan(o.max_gap)) o.max_gap = interaction_range(o.min_interaction) * o.eps;
    o.reach = io::kNaN;
  } else if (o.relation == NeighbourRelation::tiling) {
    if (std::isnan(o.reach)) o.reach = interaction_range(o.min_interaction) * o.eps;
    if (!(o.reach >= 0) || !std::isfinite(o.reach))
      throw Error(fmt::format("reach {} must be a non-negative length", o.reach));
  } else {
    o.min_interaction = io::kNaN;
    o.eps = io::kNaN;
    o.reach = io::kNaN;
  }
  return o.resolved(frame.grid.h);
}

TopologyOptions TopologyOptions::resolved(double h) const {
  TopologyOptions o = *this;
  if (std::isnan(o.max_gap)) o.max_gap = 2 * h;
  if (std::isnan(o.merge_length)) o.merge_length = std::max(1.5 * h, 0.5 * o.max_gap + 0.5 * h);
  if (std::isnan(o.min_contact)) o.min_contact = 1.5 * h;
  if (std::isnan(o.min_exposed)) o.min_exposed = o.max_gap + 2 * h;
  return o;
}

std::vector<int> tiling_labels(const io::Frame& frame, double phi_min) {
  const io::Grid& g = frame.grid;
  std::vector<int> label(std::size_t(g.size()), -1);
  std::vector<float> best(std::size_t(g.size()), float(phi_min));
  for (std::size_t c = 0; c < frame.cells.size(); ++c) {
    const io::CellRecord& cell = frame.cells[c];
    // The far field (the median of the patch's outer ring, as the trajectory
    // stores it) must lie below the threshold, or the region would be the
    // whole patch wherever no other cell is.
    const double far = io::far_field_value(cell.phi.data(), cell.patch.w, cell.patch.h);
    if (far >= phi_min)
      throw InputError(fmt::format("'{}' frame {}: cell {}: the far field of its patch ({:.5f}) is above the "
                                   "tiling relation's threshold {:.5f}: the --reach is beyond the cell's far field "
                                   "(choose a smaller --reach, or --neighbours interaction or membrane)",
                                   frame.source, frame.index, cell.label, far, phi_min));
    for (int b = 0; b < cell.patch.h; ++b)
      for (int a = 0; a < cell.patch.w; ++a) {
        if (!cell.patch.inside(a, b, g)) continue;
        const float v = cell.at(a, b);
        const std::size_t k = cell.patch.global_index(a, b, g);
        // Strictly larger (or the first to reach phi_min): the first cell wins a tie.
        if (v > best[k] || (label[k] < 0 && v >= best[k])) best[k] = v, label[k] = int(c);
      }
  }
  // Each cell keeps only the part of its region connected (4-neighbours, on
  // its patch) to its interior phi > 0: a piece of the far field above the
  // threshold away from the cell is not the cell's.
  // (A point is kept when any of its positions on the patch is reached: a
  // patch wider than a periodic box holds some points twice.)
  std::vector<char> keep(std::size_t(g.size()), 0), seen;
  std::vector<std::pair<int, int>> stack;
  for (std::size_t c = 0; c < frame.cells.size(); ++c) {
    const io::CellRecord& cell = frame.cells[c];
    const int w = cell.patch.w, h = cell.patch.h;
    seen.assign(std::size_t(w) * h, 0);
    // A point of the cell's region not reached yet: it is kept.
    auto take = [&](int a, int b) {
      char& s = seen[std::size_t(b) * w + a];
      if (s || !cell.patch.inside(a, b, g) || label[cell.patch.global_index(a, b, g)] != int(c)) return false;
      s = 1;
      keep[cell.patch.global_index(a, b, g)] = 1;
      return true;
    };
    for (int b = 0; b < h; ++b)
      for (int a = 0; a < w; ++a)
        if (cell.at(a, b) > 0 && take(a, b)) io::flood_fill4(w, h, a, b, take, stack);
  }
  for (std::size_t k = 0; k < label.size(); ++k)
    if (label[k] >= 0 && !keep[k]) label[k] = -1;
  return label;
}

namespace {

// Whether the cell's patch holds grid point (x, y).
bool patch_holds(const io::CellRecord& cell, const io::Grid& g, int x, int y) {
  const int a = g.periodic ? io::wrap_index(x - cell.patch.ox, g.nx) : x - cell.patch.ox;
  const int b = g.periodic ? io::wrap_index(y - cell.patch.oy, g.ny) : y - cell.patch.oy;
  return a >= 0 && b >= 0 && a < cell.patch.w && b < cell.patch.h;
}

}  // namespace

int fill_tiling_voids(std::vector<int>& label, const io::Frame& frame, std::int64_t max_points) {
  const io::Grid& g = frame.grid;
  if (max_points <= 0) return 0;
  const int nx = g.nx, ny = g.ny;
  const bool masked = !frame.allowed.empty();
  // The 4-neighbours of point k (x, y); -1 beyond a bounded grid's edge.
  auto neighbours = [&](int x, int y, int out[4]) {
    const int xs[4] = {x - 1, x + 1, x, x}, ys[4] = {y, y, y - 1, y + 1};
    for (int d = 0; d < 4; ++d) {
      int u = xs[d], v = ys[d];
      if (g.periodic) {
        u = io::wrap_index(u, nx);
        v = io::wrap_index(v, ny);
      } else if (u < 0 || v < 0 || u >= nx || v >= ny) {
        out[d] = -1;
        continue;
      }
      out[d] = v * nx + u;
    }
  };
  std::vector<char> seen(label.size(), 0);
  std::vector<std::int64_t> region, queue;
  int filled = 0;
  for (std::int64_t k0 = 0; k0 < std::int64_t(label.size()); ++k0) {
    if (label[k0] >= 0 || seen[k0] || (masked && !frame.allowed[k0])) continue;
    // The background region of k0, and whether it is enclosed by cells.
    region.assign(1, k0);
    seen[k0] = 1;
    bool enclosed = true;
    for (std::size_t i = 0; i < region.size(); ++i) {
      const std::int64_t k = region[i];
      int nb[4];
      neighbours(int(k % nx), int(k / nx), nb);
      for (int m : nb) {
        if (m < 0 || (masked && !frame.allowed[m])) {
          enclosed = false;
          continue;
        }
        if (label[m] >= 0 || seen[m]) continue;
        seen[m] = 1;
        region.push_back(m);
      }
    }
    if (!enclosed || std::int64_t(region.size()) > max_points) continue;
    // Breadth-first from the rim: each point takes the label of the point
    // that reached it first (neighbours in a fixed order, the region in
    // index order), if that cell's patch holds it.
    std::sort(region.begin(), region.end());
    queue.clear();
    auto take = [&](std::int64_t k, int c) {
      if (!patch_holds(frame.cells[std::size_t(c)], g, int(k % nx), int(k / nx))) return;
      label[k] = c;
      queue.push_back(k);
    };
    for (std::int64_t k : region) {
      int nb[4], best = -1;
      neighbours(int(k % nx), int(k / nx), nb);
      for (int m : nb)
        if (m >= 0 && label[m] >= 0 && (best < 0 || label[m] < best) &&
            !std::binary_search(region.begin(), region.end(), m))  // labelled before this fill
          best = label[m];
      if (best >= 0) take(k, best);
    }
    for (std::size_t i = 0; i < queue.size(); ++i) {
      const std::int64_t k = queue[i];
      int nb[4];
      neighbours(int(k % nx), int(k / nx), nb);
      for (int m : nb)
        if (m >= 0 && label[m] < 0 && std::binary_search(region.begin(), region.end(), m)) take(m, label[k]);
    }
    ++filled;
  }
  return filled;
}

io::Frame tiling_frame(const io::Frame& frame, double phi_min, double max_void_area) {
  const io::Grid& g = frame.grid;
  std::vector<int> label = tiling_labels(frame, phi_min);
  if (max_void_area > 0) fill_tiling_voids(label, frame, std::int64_t(max_void_area / (g.h * g.h)));
  io::Frame t;
  t.grid = g;
  t.time = frame.time;
  t.step = frame.step;
  t.index = frame.index;
  t.source = frame.source;
  t.allowed = frame.allowed;
  t.cells.reserve(frame.cells.size());
  for (std::size_t c = 0; c < frame.cells.size(); ++c) {
    const io::CellRecord& cell = frame.cells[c];
    io::CellRecord r;
    r.label = cell.label;
    r.patch = cell.patch;
    r.phi.assign(cell.phi.size(), -1.0f);
    for (int b = 0; b < cell.patch.h; ++b)
      for (int a = 0; a < cell.patch.w; ++a)
        if (cell.patch.inside(a, b, g) && label[cell.patch.global_index(a, b, g)] == int(c))
          r.phi[std::size_t(b) * cell.patch.w + a] = 1.0f;
    t.cells.push_back(std::move(r));
  }
  return t;
}

Topology frame_topology(const io::Frame& frame, const std::vector<CellShape>& shapes, const TopologyOptions& options,
                        const std::vector<double>& extra_merge_lengths) {
  const io::Grid& g = frame.grid;
  const double h = g.h;
  Topology topo;
  topo.options = options.resolved(h);
  const TopologyOptions& o = topo.options;
  const int n_cells = int(shapes.size());
  topo.neighbours.resize(std::size_t(n_cells));

  // Two samples of different cells bridge when
  //  - they are at most max_gap + h apart (touching cells have samples half a
  //    pixel apart; another half pixel admits the diagonal pairs along a
  //    membrane), or
  //  - the Euclidean distance between the cells' boundaries there
  //    (boundary_gap: pixel squares for label masks, phi = 0 crossings for
  //    phase fields) is positive and at most max_gap plus half a grid spacing
  //    for the discretisation of the boundary, so that a gap of g pixels is
  //    bridged at --max-gap g whatever its direction.
  // Pixels that touch (gap 0, edge or corner) are left to the first rule, which
  // keeps a corner contact from being a membrane.
  const double gap_max = o.max_gap + 0.5 * h;
  const double near = o.max_gap + 1.0 * h;
  // Samples lie within 0.75 sqrt(2) h of their pixel square or crossing: no
  // bridging pair is farther apart than this (for the periodic halo).
  const double d_max = std::max(near, gap_max + 2.2 * h);

  // Sample list: originals first, then periodic images within a halo.
  std::vector<std::pair<Point, int>> pts;
  std::vector<int> cell_of, sample_of, original;
  for (int c = 0; c < n_cells; ++c) {
    const auto& smp = shapes[std::size_t(c)].samples;
    for (std::size_t k = 0; k < smp.size(); ++k) {
      pts.emplace_back(Point(smp[k][0], smp[k][1]), int(cell_of.size()));
      cell_of.push_back(c);
      sample_of.push_back(int(k));
      original.push_back(int(original.size()));
    }
  }
  // Interaction relation: the pairs of cells that interact as neighbours.
  const bool by_interaction = o.relation == NeighbourRelation::interaction;
  std::vector<std::vector<char>> interacting;
  std::map<std::pair<int, int>, std::pair<double, double>> interaction;  // (length, threshold)
  if (by_interaction) {
    interacting.assign(std::size_t(n_cells), std::vector<char>(std::size_t(n_cells), 0));
    const double c0 = flat_contact_interaction(0.0);
    for (const PairInteraction& p : pair_interactions(frame, o.eps)) {
      const double area = 0.5 * (shapes[std::size_t(p.a)].geometry.area + shapes[std::size_t(p.b)].geometry.area);
      const double side = std::sqrt(2.0 * std::max(area, 0.0) / (3.0 * std::sqrt(3.0)));
      const double threshold = o.min_interaction * side;
      const double len = p.value / c0;
      if (len >= 0.01 * threshold) interaction[{p.a, p.b}] = {len, threshold};
      if (len >= threshold && threshold > 0) {
        interacting[std::size_t(p.a)][std::size_t(p.b)] = interacting[std::size_t(p.b)][std::size_t(p.a)] = 1;
        topo.neighbours[std::size_t(p.a)].push_back(p.b);
        topo.neighbours[std::size_t(p.b)].push_back(p.a);
      }
    }
  }
  // Do the boundaries at points i and j (indices into pts) bridge?
  auto bridges = [&](int i, int j) {
    if (by_interaction && !interacting[std::size_t(cell_of[std::size_t(i)])][std::size_t(cell_of[std::size_t(j)])])
      return false;
    if (CGAL::squared_distance(pts[std::size_t(i)].first, pts[std::size_t(j)].first) <= near * near) return true;
    const int ci = cell_of[std::size_t(i)], cj = cell_of[std::size_t(j)];
    const double gap = boundary_gap(shapes[std::size_t(ci)], std::size_t(sample_of[std::size_t(i)]),
                                    shapes[std::size_t(cj)], std::size_t(sample_of[std::size_t(j)]), g);
    return gap > 0 && gap <= gap_max;
  };
  const int n_orig = int(cell_of.size());
  topo.exposed_length.assign(std::size_t(n_cells), 0.0);
  if (n_orig < 3) return topo;
  std::vector<char> bridged(std::size_t(n_orig), 0);  // per original sample
  if (g.periodic) {
    // CGAL 5.5's periodic triangulation needs a square box; simulation boxes can
    // be rectangular, so the periodic images within a halo are added instead.
    // The halo is much wider than any edge or cluster we look at, so the
    // triangulation inside the box equals the periodic one where it matters.
    double merge_max = o.merge_length;
    for (double ml : extra_merge_lengths) merge_max = std::max(merge_max, ml);
    const double halo = std::min({2 * d_max + merge_max + 4 * h, 0.5 * g.lx(), 0.5 * g.ly()});
    const double lx = g.lx(), ly = g.ly();
    for (int i = 0; i < n_orig; ++i) {
      const double x = pts[std::size_t(i)].first.x(), y = pts[std::size_t(i)].first.y();
      const int sx = x < halo ? 1 : (x > lx - halo ? -1 : 0);
      const int sy = y < halo ? 1 : (y > ly - halo ? -1 : 0);
      auto add = [&](int ix, int iy) {
        pts.emplace_back(Point(x + ix * lx, y + iy * ly), int(cell_of.size()));
        cell_of.push_back(cell_of[std::size_t(i)]);
        sample_of.push_back(sample_of[std::size_t(i)]);
        original.push_back(i);
      };
      if (sx) add(sx, 0);
      if (sy) add(0, sy);
      if (sx && sy) add(sx, sy);
    }
  }
  auto in_box = [&](double x, double y) { return !g.periodic || (x >= 0 && x < g.lx() && y >= 0 && y < g.ly()); };

  Delaunay dt;
  dt.insert(pts.begin(), pts.end());

  // Membrane length per bridged pair, from the Voronoi edges dual to bridging edges.
  std::map<std::pair<int, int>, double> contact;
  for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
    const auto f = e->first;
    const int i = e->second;
    const auto v1 = f->vertex(Delaunay::cw(i)), v2 = f->vertex(Delaunay::ccw(i));
    const int c1 = cell_of[std::size_t(v1->info())], c2 = cell_of[std::size_t(v2->info())];
    if (c1 == c2) continue;
    const Point& p1 = v1->point();
    const Point& p2 = v2->point();
    if (!bridges(v1->info(), v2->info())) continue;
    bridged[std::size_t(original[std::size_t(v1->info())])] = 1;
    bridged[std::size_t(original[std::size_t(v2->info())])] = 1;
    if (!in_box(0.5 * (p1.x() + p2.x()), 0.5 * (p1.y() + p2.y()))) continue;  // one image per edge
    const auto g2 = f->neighbor(i);
    double len = 0;
    if (!dt.is_infinite(f) && !dt.is_infinite(g2))
      len = std::sqrt(CGAL::squared_distance(dt.circumcenter(f), dt.circumcenter(g2)));
    contact[{std::min(c1, c2), std::max(c1, c2)}] += len;
  }
  if (by_interaction) {
    for (const auto& [pair, lt] : interaction) contact.emplace(pair, 0.0);  // adds the pairs not bridged
    for (const auto& [pair, len] : contact) {
      const auto it = interaction.find(pair);
      topo.contacts.push_back({pair.first, pair.second, len, it == interaction.end() ? 0.0 : it->second.first});
    }
  } else {
    for (const auto& [pair, len] : contact) {
      topo.contacts.push_back({pair.first, pair.second, len});
      if (len >= o.min_contact) {
        topo.neighbours[std::size_t(pair.first)].push_back(pair.second);
        topo.neighbours[std::size_t(pair.second)].push_back(pair.first);
      }
    }
  }
  for (auto& nb : topo.neighbours) std::sort(nb.begin(), nb.end());

  // Exposed boundary: the longest circular run of unbridged samples along each
  // contour, measured along the contour. Samples within max_gap + h of the
  // edge of a bounded grid face the field of view's edge, not background.
  if (!g.periodic) {
    const double m = o.max_gap + h;
    for (int i = 0; i < n_orig; ++i) {
      const double x = pts[std::size_t(i)].first.x(), y = pts[std::size_t(i)].first.y();
      if (x < m || y < m || x > (g.nx - 1) * h - m || y > (g.ny - 1) * h - m) bridged[std::size_t(i)] = 1;
    }
  }
  {
    int first = 0;  // index of the cell's first sample in the original list
    for (int c = 0; c < n_cells; ++c) {
      const CellShape& sh = shapes[std::size_t(c)];
      double best = 0;
      for (std::size_t l = 0; l < sh.contours.size(); ++l) {
        const Contour& ct = sh.contours[l];
        const std::vector<int>& idx = sh.contour_samples[l];
        const std::size_t n = idx.size();
        if (n == 0) continue;
        auto exposed = [&](std::size_t k) { return !bridged[std::size_t(first + idx[k % n])]; };
        std::size_t start = n;  // a bridged point to start from (none: the whole loop)
        for (std::size_t k = 0; k < n; ++k)
          if (!exposed(k)) {
            start = k;
            break;
          }
        if (start == n) {
          double len = 0;
          for (std::size_t k = 0; k < n; ++k)
            len += std::hypot(ct[(k + 1) % n][0] - ct[k][0], ct[(k + 1) % n][1] - ct[k][1]);
          best = std::max(best, len);
          continue;
        }
        double run = 0;
        for (std::size_t s = 1; s <= n; ++s) {
          const std::size_t k = start + s, kp = k - 1;
          if (exposed(k) && exposed(kp)) {
            run += std::hypot(ct[k % n][0] - ct[kp % n][0], ct[k % n][1] - ct[kp % n][1]);
            best = std::max(best, run);
          } else {
            run = 0;
          }
        }
      }
      topo.exposed_length[std::size_t(c)] = best;
      first += int(sh.samples.size());
    }
  }

  // Junction triangles -> vertex candidates.
  std::vector<JunctionCandidate> cand;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
    int c[3], id[3];
    Point p[3];
    for (int k = 0; k < 3; ++k) {
      id[k] = f->vertex(k)->info();
      c[k] = cell_of[std::size_t(id[k])];
      p[k] = f->vertex(k)->point();
    }
    if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) continue;
    int n_bridges = 0;
    for (int k = 0; k < 3; ++k)
      if (bridges(id[k], id[(k + 1) % 3])) ++n_bridges;
    if (n_bridges < 2) continue;
    const double x = (p[0].x() + p[1].x() + p[2].x()) / 3, y = (p[0].y() + p[1].y() + p[2].y()) / 3;
    if (!in_box(x, y)) continue;
    cand.push_back({{x, y}, {c[0], c[1], c[2]}});
  }

  topo.vertices = cluster_junctions(cand, o.merge_length, g);
  topo.extra_vertices.reserve(extra_merge_lengths.size());
  for (double ml : extra_merge_lengths) topo.extra_vertices.push_back(cluster_junctions(cand, ml, g));
  return topo;
}

}  // namespace cellfield::analysis
