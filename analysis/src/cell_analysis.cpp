#include "cellfield/analysis/cell_analysis.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <map>

#include "cellfield/analysis/bond_order.hpp"
#include "cellfield/analysis/tracks.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/io/flood_fill.hpp"
#include "choice.hpp"

namespace cellfield::analysis {

RimCells parse_rim_cells(const std::string& name) {
  return detail::parse_choice<RimCells>(name, "rim-cell mode",
                                        {{"auto", RimCells::automatic}, {"on", RimCells::on}, {"off", RimCells::off}});
}

double border_margin(const io::Grid& grid, const TopologyOptions& resolved) { return grid.h + resolved.max_gap; }

namespace {

void check_rosette_fractions(const CellAnalysisOptions& opts) {
  for (double f : opts.rosette_radius_fractions)
    if (!(f > 0) || !std::isfinite(f))
      throw InputError(fmt::format("rosette radius fraction {} must be positive and finite", f));
}

}  // namespace

FrameAnalysis analyze_frame(const io::Frame& frame, const CellAnalysisOptions& opts) {
  // Checked here, before the parallel per-cell loop (which must not throw).
  if (!(frame.grid.h > 0) || frame.grid.nx <= 0 || frame.grid.ny <= 0)
    throw InputError(fmt::format("'{}' frame {}: invalid grid {}x{} with spacing {}", frame.source, frame.index,
                                 frame.grid.nx, frame.grid.ny, frame.grid.h));
  for (const auto& c : frame.cells) {
    if (c.patch.w <= 0 || c.patch.h <= 0 || c.phi.size() != std::size_t(c.patch.w) * c.patch.h)
      throw InputError(fmt::format("'{}' frame {}: cell {} has a patch of {}x{} but {} values", frame.source,
                                   frame.index, c.label, c.patch.w, c.patch.h, c.phi.size()));
    for (float v : c.phi)
      if (!std::isfinite(v))
        throw InputError(fmt::format("'{}' frame {}: cell {} has non-finite phase-field values", frame.source,
                                     frame.index, c.label));
  }
  FrameAnalysis fa;
  const TopologyOptions topo = opts.topology.resolved(frame);
  fa.shapes = frame_shapes(frame, border_margin(frame.grid, topo));
  double mean_area = 0;  // of the frame's cells (0 without cells)
  for (const CellShape& c : fa.shapes) mean_area += c.geometry.area;
  if (!fa.shapes.empty()) mean_area /= double(fa.shapes.size());
  if (!opts.rosette_radius_fractions.empty()) {
    const double radius = std::sqrt(mean_area / M_PI);
    check_rosette_fractions(opts);
    // A frame without cells keeps a positive length (the clustering's bucket size).
    for (double f : opts.rosette_radius_fractions)
      fa.extra_merge_lengths.push_back(radius > 0 ? f * radius : topo.merge_length);
  }
  if (topo.relation == NeighbourRelation::tiling) {
    // The membrane relation on the tiling's label map (topology.hpp); the
    // geometry stays that of the phase fields.
    TopologyOptions used = topo;
    if (std::isnan(used.max_void)) used.max_void = kDefaultMaxVoid * mean_area;
    const io::Frame tiles =
        tiling_frame(frame, std::tanh(-topo.reach / (std::sqrt(2.0) * topo.eps)), used.max_void);
    TopologyOptions membrane = used;
    membrane.relation = NeighbourRelation::membrane;
    fa.topology =
        frame_topology(tiles, frame_shapes(tiles, border_margin(frame.grid, topo)), membrane, fa.extra_merge_lengths);
    fa.topology.options = used;
  } else {
    fa.topology = frame_topology(frame, fa.shapes, topo, fa.extra_merge_lengths);
  }
  bool rim = opts.rim == RimCells::on;
  if (opts.rim == RimCells::automatic) {
    const bool image = std::all_of(fa.shapes.begin(), fa.shapes.end(), [](const CellShape& s) { return s.binary; });
    rim = image || !frame.allowed.empty();
  }
  fa.rim.assign(fa.shapes.size(), 0);
  if (rim)
    for (std::size_t i = 0; i < fa.shapes.size(); ++i)
      if (fa.topology.exposed_length[i] >= fa.topology.options.min_exposed) {
        fa.rim[i] = 1;
        fa.shapes[i].geometry.on_border = true;
      }
  std::vector<Vec2> centres;
  centres.reserve(fa.shapes.size());
  for (const auto& s : fa.shapes) centres.push_back(s.geometry.com);
  fa.psi6 = bond_order_psi6(centres, fa.topology.neighbours, frame.grid);
  fa.pieces.assign(frame.cells.size(), 0);
  for (std::size_t i = 0; i < frame.cells.size(); ++i) {
    const io::CellRecord& c = frame.cells[i];
    fa.pieces[i] = int(io::pieces_above(c.phi.data(), c.patch.w, c.patch.h, 0.0f).size());
  }
  // A vertex near the image edge may miss a cell outside the field of view.
  auto on_border = [&](const std::vector<Vertex>& vertices, double merge_length) {
    const double reach = topo.max_gap + merge_length;
    const io::Grid& g = frame.grid;
    std::vector<char> flags;
    flags.reserve(vertices.size());
    for (const auto& v : vertices) {
      const bool near = !g.periodic && (v.position[0] < reach || v.position[1] < reach ||
                                        v.position[0] > g.lx() - g.h - reach || v.position[1] > g.ly() - g.h - reach);
      flags.push_back(near ? 1 : 0);
    }
    return flags;
  };
  fa.vertex_on_border = on_border(fa.topology.vertices, topo.merge_length);
  for (std::size_t e = 0; e < fa.topology.extra_vertices.size(); ++e)
    fa.extra_vertex_on_border.push_back(on_border(fa.topology.extra_vertices[e], fa.extra_merge_lengths[e]));
  return fa;
}

Coverage frame_coverage(const io::Frame& frame) {
  const io::Grid& g = frame.grid;
  std::vector<std::uint8_t> count(std::size_t(g.nx) * std::size_t(g.ny), 0);
  for (const auto& c : frame.cells)
    for (int b = 0; b < c.patch.h; ++b)
      for (int a = 0; a < c.patch.w; ++a) {
        if (!(c.phi[std::size_t(b) * c.patch.w + a] > 0.0f) || !c.patch.inside(a, b, g)) continue;
        auto& n = count[c.patch.global_index(a, b, g)];
        if (n < 2) ++n;
      }
  // In a confinement only the points inside the wall count (frame.allowed).
  std::size_t one = 0, two = 0, total_points = 0;
  for (std::size_t k = 0; k < count.size(); ++k) {
    if (!frame.allowed.empty() && !frame.allowed[k]) continue;
    ++total_points;
    one += count[k] >= 1;
    two += count[k] >= 2;
  }
  const double total = double(std::max<std::size_t>(total_points, 1));
  return {double(one) / total, double(two) / total};
}

namespace {

struct Row {
  int frame;
  double time;
  int label, track;
  CellGeometry geo;
  int q;
  double psi6;
  Vec2 v;
  bool rim;
  int pieces;
};

}  // namespace

CellAnalysisResult analyze_cells(const io::FrameSource& source, const CellAnalysisOptions& opts) {
  CellAnalysisResult res;
  res.vertices = io::Table({"frame", "x", "y", "degree", "on_border"});
  res.msd = io::Table({"lag", "time", "msd", "n"});
  res.contours = io::Table({"frame", "label", "loop", "x", "y"});
  const int n_frames = source.n_frames();
  if (n_frames <= 0) throw InputError(fmt::format("{}: no frames", source.description()));

  CellTracker tracker(source.is_simulation());
  std::vector<Row> rows;
  long n_vertices = 0, n_rosettes = 0, n_vertices_all = 0;
  check_rosette_fractions(opts);  // before any frame is read
  // Per rosette radius fraction: vertices, rosettes, and the sum of the frames' merge lengths.
  const std::size_t n_extra = opts.rosette_radius_fractions.size();
  std::vector<long> extra_vertices(n_extra, 0), extra_rosettes(n_extra, 0);
  std::vector<double> extra_length_sum(n_extra, 0.0);
  TopologyOptions resolved;
  double covered_sum = 0, overlap_sum = 0, overlap_max = 0, overlap_last = 0;
  // Per frame: the coverage (simulations), and the vertices and rosettes counted
  // as the pooled figures count them (frames.csv).
  std::vector<Coverage> frame_cov(std::size_t(n_frames), Coverage{io::kNaN, io::kNaN});
  std::vector<long> frame_vertices(std::size_t(n_frames), 0), frame_rosettes(std::size_t(n_frames), 0);
  // Frames are read in order (sources need not be thread-safe) and analysed a
  // batch at a time, one frame per thread; a single frame instead uses the
  // threads inside analyze_frame. Either way each result depends only on its
  // frame, and everything order-dependent (tracking, tables) runs serially.
  const int batch = std::max(1, omp_get_max_threads());
  std::vector<io::Frame> frames;
  std::vector<FrameAnalysis> analyses;
  for (int k = 0; k < n_frames; ++k) {
    if ((k % batch) == 0) {
      const int n = std::min(batch, n_frames - k);
      frames.clear();
      for (int j = 0; j < n; ++j) {
        frames.push_back(source.read(k + j));
        if (frames.back().cells.empty())
          throw InputError(fmt::format("'{}' frame {}: no cells", frames.back().source, k + j));
      }
      analyses.assign(std::size_t(n), {});
      if (n == 1) {
        analyses[0] = analyze_frame(frames[0], opts);
      } else {
        std::vector<std::exception_ptr> errors(static_cast<std::size_t>(n));
#pragma omp parallel for schedule(dynamic, 1)
        for (int j = 0; j < n; ++j) {
          try {
            analyses[std::size_t(j)] = analyze_frame(frames[std::size_t(j)], opts);
          } catch (...) {  // exceptions must not leave the parallel region
            errors[std::size_t(j)] = std::current_exception();
          }
        }
        for (const auto& e : errors)  // the first failing frame, as a serial run would report
          if (e) std::rethrow_exception(e);
      }
    }
    const io::Frame& frame = frames[std::size_t(k % batch)];
    const FrameAnalysis& fa = analyses[std::size_t(k % batch)];
    resolved = fa.topology.options;
    const CellTracker::Step step = tracker.add(frame, fa.shapes);
    if (source.is_simulation()) {
      const Coverage cov = frame_coverage(frame);
      covered_sum += cov.covered;
      overlap_sum += cov.overlap;
      overlap_max = std::max(overlap_max, cov.overlap);
      overlap_last = cov.overlap;
      frame_cov[std::size_t(k)] = cov;
    }
    for (std::size_t i = 0; i < fa.shapes.size(); ++i)
      rows.push_back({k, frame.time, frame.cells[i].label, step.track[i], fa.shapes[i].geometry,
                      int(fa.topology.neighbours[i].size()), fa.psi6[i], step.velocity[i], fa.rim[i] != 0,
                      fa.pieces[i]});
    for (std::size_t v = 0; v < fa.topology.vertices.size(); ++v) {
      const Vertex& vx = fa.topology.vertices[v];
      res.vertices.add_row({std::int64_t(k), vx.position[0], vx.position[1], std::int64_t(vx.degree()),
                            std::int64_t(fa.vertex_on_border[v])});
      ++n_vertices_all;
      if (fa.vertex_on_border[v] && !opts.include_border) continue;
      ++n_vertices;
      ++frame_vertices[std::size_t(k)];
      if (vx.degree() >= 4) ++n_rosettes, ++frame_rosettes[std::size_t(k)];
    }
    for (std::size_t e = 0; e < n_extra; ++e) {
      extra_length_sum[e] += fa.extra_merge_lengths[e];
      const std::vector<Vertex>& vs = fa.topology.extra_vertices[e];
      for (std::size_t v = 0; v < vs.size(); ++v) {
        if (fa.extra_vertex_on_border[e][v] && !opts.include_border) continue;
        ++extra_vertices[e];
        if (vs[v].degree() >= 4) ++extra_rosettes[e];
      }
    }
    if (k == (opts.contour_frame == kLastFrame ? n_frames - 1 : opts.contour_frame) ||
        std::find(opts.snapshot_frames.begin(), opts.snapshot_frames.end(), k) != opts.snapshot_frames.end())
      for (std::size_t i = 0; i < fa.shapes.size(); ++i)
        for (std::size_t l = 0; l < fa.shapes[i].contours.size(); ++l)
          for (const Vec2& p : fa.shapes[i].contours[l])
            res.contours.add_row({std::int64_t(k), std::int64_t(frame.cells[i].label), std::int64_t(l), p[0], p[1]});
  }

  nlohmann::json& s = res.summary;
  // Pooled statistics over all frames.
  std::vector<int> q_used;
  std::vector<double> ar_used, s_used, psi_used;
  std::vector<std::size_t> used_rows;
  long n_border = 0, n_rim = 0, n_pieces = 0;
  int most_pieces_frame = 0;
  std::map<int, int> pieces_per_frame;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    if (rows[r].pieces > 1) {
      ++n_pieces;
      most_pieces_frame = std::max(most_pieces_frame, ++pieces_per_frame[rows[r].frame]);
    }
    if (rows[r].geo.on_border) ++n_border;
    if (rows[r].rim) ++n_rim;
    if (rows[r].geo.on_border && !opts.include_border) continue;
    used_rows.push_back(r);
    q_used.push_back(rows[r].q);
    ar_used.push_back(rows[r].geo.aspect_ratio);
    s_used.push_back(std::hypot(rows[r].geo.shape[0], rows[r].geo.shape[1]));
    psi_used.push_back(rows[r].psi6);
  }
  const std::vector<double> x_used = k_gamma_variable(ar_used, s_used, opts.kgamma);
  std::vector<double> x_row(rows.size(), io::kNaN);
  for (std::size_t u = 0; u < used_rows.size(); ++u) x_row[used_rows[u]] = x_used[u];

  res.cells = io::Table({"frame",     "time",         "label",       "track",    "x",   "y",     "area",
                         "perimeter", "aspect_ratio", "orientation", "S11",      "S12", "q",     "on_border",
                         "psi6",      "vx",           "vy",          "kgamma_x", "rim", "pieces"});
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const Row& w = rows[r];
    res.cells.add_row({std::int64_t(w.frame),
                       w.time,
                       std::int64_t(w.label),
                       std::int64_t(w.track),
                       w.geo.com[0],
                       w.geo.com[1],
                       w.geo.area,
                       w.geo.perimeter,
                       w.geo.aspect_ratio,
                       w.geo.orientation,
                       w.geo.shape[0],
                       w.geo.shape[1],
                       std::int64_t(w.q),
                       std::int64_t(w.geo.on_border ? 1 : 0),
                       w.psi6,
                       w.v[0],
                       w.v[1],
                       x_row[r],
                       std::int64_t(w.rim ? 1 : 0),
                       std::int64_t(w.pieces)});
  }
  // Per track: the time average of psi6 and of the speed.
  struct TrackSum {
    int label = 0, first = 0, last = 0, n = 0, n_speed = 0;
    double psi6 = 0, speed = 0;
    bool border = false;
  };
  std::map<int, TrackSum> ts;
  for (const Row& w : rows) {
    auto [it, fresh] = ts.try_emplace(w.track);
    TrackSum& t = it->second;
    if (fresh) t.label = w.label, t.first = w.frame;
    t.last = w.frame;
    ++t.n;
    t.psi6 += w.psi6;
    t.border = t.border || w.geo.on_border;
    if (std::isfinite(w.v[0])) {
      t.speed += std::hypot(w.v[0], w.v[1]);
      ++t.n_speed;
    }
  }
  res.tracks =
      io::Table({"track", "label", "first_frame", "last_frame", "n_frames", "mean_psi6", "mean_speed", "on_border"});
  for (const auto& [id, t] : ts)
    res.tracks.add_row({std::int64_t(id), std::int64_t(t.label), std::int64_t(t.first), std::int64_t(t.last),
                        std::int64_t(t.n), t.psi6 / t.n, t.n_speed ? t.speed / t.n_speed : io::kNaN,
                        std::int64_t(t.border ? 1 : 0)});
  s["n_tracks"] = ts.size();

  // Per frame: the pooled statistics of that frame alone (cells on the border
  // left out unless include_border, as in the pooled figures), so that a run's
  // time course can be read without analysing one frame at a time.
  struct FrameSum {
    double time = io::kNaN;
    long n = 0, used = 0, pieces = 0, n_speed = 0;
    double q = 0, q6 = 0, ar = 0, speed = 0;
  };
  std::vector<FrameSum> per_frame(static_cast<std::size_t>(n_frames));
  for (const Row& w : rows) {
    FrameSum& f = per_frame[std::size_t(w.frame)];
    f.time = w.time;
    ++f.n;
    if (w.pieces > 1) ++f.pieces;
    if (w.geo.on_border && !opts.include_border) continue;
    ++f.used;
    f.q += w.q;
    f.q6 += double(w.q - 6) * double(w.q - 6);
    f.ar += w.geo.aspect_ratio;
    if (std::isfinite(w.v[0])) {
      f.speed += std::hypot(w.v[0], w.v[1]);
      ++f.n_speed;
    }
  }
  res.frames = io::Table({"frame", "time", "n_cells", "n_cells_used", "mean_q", "mu", "mean_aspect_ratio", "mean_speed",
                          "n_vertices", "n_rosettes", "cells_in_pieces", "covered_fraction", "overlap_fraction"});
  for (int k = 0; k < n_frames; ++k) {
    const FrameSum& f = per_frame[std::size_t(k)];
    const double u = double(f.used);
    res.frames.add_row({std::int64_t(k), f.time, std::int64_t(f.n), std::int64_t(f.used), f.used ? f.q / u : io::kNaN,
                        f.used ? f.q6 / u : io::kNaN, f.used ? f.ar / u : io::kNaN,
                        f.n_speed ? f.speed / double(f.n_speed) : io::kNaN,
                        std::int64_t(frame_vertices[std::size_t(k)]), std::int64_t(frame_rosettes[std::size_t(k)]),
                        std::int64_t(f.pieces), frame_cov[std::size_t(k)].covered, frame_cov[std::size_t(k)].overlap});
  }

  for (const auto& m : tracker.msd()) res.msd.add_row({std::int64_t(m.lag), m.time, m.msd, std::int64_t(m.n)});

  s["schema"] = kCellAnalysisSchema;
  s["input"] = source.description();
  s["is_simulation"] = source.is_simulation();
  s["n_frames"] = n_frames;
  s["figure_frame"] = opts.contour_frame == kLastFrame ? n_frames - 1 : opts.contour_frame;
  s["snapshot_frames"] = opts.snapshot_frames;
  s["n_cells"] = rows.size();
  s["n_cells_used"] = used_rows.size();
  s["n_border_cells"] = n_border;
  s["n_rim_cells"] = n_rim;
  s["n_cells_in_pieces"] = n_pieces;
  s["cells_in_pieces_fraction"] = rows.empty() ? 0.0 : double(n_pieces) / double(rows.size());
  s["cells_in_pieces_max"] = most_pieces_frame;
  if (source.is_simulation()) {
    s["covered_fraction"] = covered_sum / n_frames;
    s["overlap_fraction"] = overlap_sum / n_frames;
    s["overlap_fraction_max"] = overlap_max;
    s["overlap_fraction_last"] = overlap_last;
  } else {
    for (const char* key : {"covered_fraction", "overlap_fraction", "overlap_fraction_max", "overlap_fraction_last"})
      s[key] = nullptr;
  }
  s["include_border"] = opts.include_border;
  s["neighbour_relation"] = to_string(resolved.relation);
  s["min_interaction"] =
      resolved.relation == NeighbourRelation::interaction || resolved.relation == NeighbourRelation::tiling
          ? nlohmann::json(resolved.min_interaction)
          : nlohmann::json();
  s["reach"] = resolved.relation == NeighbourRelation::tiling ? nlohmann::json(resolved.reach) : nlohmann::json();
  s["max_void"] = resolved.relation == NeighbourRelation::tiling ? nlohmann::json(resolved.max_void) : nlohmann::json();
  s["max_gap"] = resolved.max_gap;
  s["merge_length"] = resolved.merge_length;
  s["min_contact"] = resolved.min_contact;
  s["min_exposed"] = resolved.min_exposed;
  s["rim_cells"] = opts.rim == RimCells::automatic ? "auto" : (opts.rim == RimCells::on ? "on" : "off");
  s["solid_threshold"] = kSolidThreshold;
  s["n_vertices"] = n_vertices;
  s["n_vertices_all"] = n_vertices_all;
  s["n_rosettes"] = n_rosettes;
  s["rosette_ratio"] = n_vertices > 0 ? nlohmann::json(double(n_rosettes) / double(n_vertices)) : nlohmann::json();
  s["rosette_ratio_by_merge_length"] = nlohmann::json::array();
  for (std::size_t e = 0; e < n_extra; ++e)
    s["rosette_ratio_by_merge_length"].push_back(
        {{"radius_fraction", opts.rosette_radius_fractions[e]},
         {"merge_length", n_frames > 0 ? extra_length_sum[e] / double(n_frames) : 0.0},
         {"n_vertices", extra_vertices[e]},
         {"n_rosettes", extra_rosettes[e]},
         {"rosette_ratio", extra_vertices[e] > 0 ? nlohmann::json(double(extra_rosettes[e]) / double(extra_vertices[e]))
                                                 : nlohmann::json()}});
  s["k_gamma_variable"] = to_string(opts.kgamma);
  s["P_q"] = nlohmann::json::object();
  s["q_counts"] = nlohmann::json::object();
  if (!q_used.empty()) {
    const CoordinationStats cs = coordination_stats(q_used);
    for (const auto& [q, p] : cs.P_q) s["P_q"][std::to_string(q)] = p;
    for (const auto& [q, c] : cs.counts) s["q_counts"][std::to_string(q)] = c;
    s["mean_q"] = cs.mean_q;
    s["mu"] = cs.mu;
    s["phase"] = cs.solid ? "solid" : "liquid";
    double ar = 0, psi = 0;
    for (double a : ar_used) ar += a;
    for (double p : psi_used) psi += p;
    s["mean_aspect_ratio"] = ar / double(ar_used.size());
    s["mean_psi6"] = psi / double(psi_used.size());
  } else {
    for (const char* key : {"mean_q", "mu", "phase", "mean_aspect_ratio", "mean_psi6"}) s[key] = nullptr;
    s["note"] = "every cell touches the border; rerun with --include-border";
  }
  // The chosen variable's fit, and every variable's side by side.
  auto fit_into = [](nlohmann::json& j, const std::vector<double>& x) {
    j["k_gamma"] = nullptr;
    j["k_gamma_ci"] = nullptr;
    j["k_gamma_n"] = 0;
    try {
      const KGammaFit fit = fit_k_gamma(x);
      j["k_gamma"] = fit.k;
      j["k_gamma_ci"] = {fit.ci_low, fit.ci_high};
      j["k_gamma_n"] = fit.n;
    } catch (const Error& e) {
      j["k_gamma_note"] = e.what();
    }
  };
  fit_into(s, x_used);
  s["k_gamma_by_variable"] = nlohmann::json::object();
  for (KGammaVariable v : kKGammaVariables) {
    nlohmann::json one;
    fit_into(one, k_gamma_variable(ar_used, s_used, v));
    s["k_gamma_by_variable"][to_string(v)] = {
        {"k", one["k_gamma"]}, {"ci", one["k_gamma_ci"]}, {"n", one["k_gamma_n"]}};
    if (one.contains("k_gamma_note")) s["k_gamma_by_variable"][to_string(v)]["note"] = one["k_gamma_note"];
  }
  return res;
}

}  // namespace cellfield::analysis
