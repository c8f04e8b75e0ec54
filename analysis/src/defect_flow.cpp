#include "cellfield/analysis/defect_flow.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/analysis/correlation.hpp"
#include "cellfield/analysis/tracks.hpp"
#include "cellfield/analysis/velocity_field.hpp"
#include "cellfield/io/error.hpp"

namespace cellfield::analysis {

namespace {

double or_default(double v, double d) { return std::isnan(v) ? d : v; }

double finite_or_nan(double v) { return std::isfinite(v) ? v : io::kNaN; }

// Streams frames with their shapes and cell velocities.
class CellStream {
 public:
  explicit CellStream(const io::FrameSource& src) : src_(src), tracker_(src.is_simulation()) {}
  int n() const { return src_.n_frames(); }
  io::Frame frame(int k, FrameCells& out) {
    io::Frame f = src_.read(k);
    if (!(f.grid.h > 0) || f.grid.nx < 2 || f.grid.ny < 2)
      throw InputError(fmt::format("'{}' frame {}: invalid grid {}x{} with spacing {}", f.source, k, f.grid.nx,
                                   f.grid.ny, f.grid.h));
    const TopologyOptions topo = TopologyOptions{}.resolved(f.grid.h);
    out.shapes = frame_shapes(f, border_margin(f.grid, topo));
    const CellTracker::Step st = tracker_.add(f, out.shapes);
    out.centres.clear();
    out.velocities.clear();
    for (std::size_t i = 0; i < f.cells.size(); ++i) {
      out.centres.push_back(out.shapes[i].geometry.com);
      const auto& v = f.cells[i].velocity;
      out.velocities.push_back(std::isfinite(v[0]) && std::isfinite(v[1]) ? Vec2{v[0], v[1]} : st.velocity[i]);
    }
    return f;
  }

 private:
  const io::FrameSource& src_;
  CellTracker tracker_;
};

bool any_velocity(const FrameCells& fc) {
  for (const Vec2& v : fc.velocities)
    if (std::isfinite(v[0]) && std::isfinite(v[1])) return true;
  return false;
}

nlohmann::json grid_json(const io::Grid& g) {
  return {{"nx", g.nx}, {"ny", g.ny}, {"h", g.h}, {"periodic", g.periodic}};
}

// The mean cell radius of frame 0, the scale of every default length.
double first_frame_radius(const io::Frame& f, const FrameCells& fc) {
  const double radius = mean_cell_radius(fc.shapes);
  if (!(radius > 0)) throw InputError(fmt::format("'{}' frame 0: no cells", f.source));
  return radius;
}

// What the velocity analyses (flow, confinement) take from frame 0: its grid,
// the mean cell radius and the grid the velocities are sampled on (`spacing`,
// default a quarter of the radius).
struct VelocityScales {
  io::Grid grid, sampling;
  double radius = 0;
};

VelocityScales velocity_scales(const io::Frame& f, const FrameCells& fc, double spacing) {
  VelocityScales v;
  v.grid = f.grid;
  v.radius = first_frame_radius(f, fc);
  v.sampling = sampling_grid(f.grid, or_default(spacing, 0.25 * v.radius));
  return v;
}

// The summary keys the velocity analyses share.
void velocity_summary(nlohmann::json& s, const char* schema, const io::FrameSource& source, long used,
                      const VelocityScales& v) {
  s["schema"] = schema;
  s["input"] = source.description();
  s["n_frames"] = source.n_frames();
  s["n_frames_used"] = used;
  s["grid"] = grid_json(v.grid);
  s["velocity_grid"] = grid_json(v.sampling);
  s["mean_cell_radius"] = v.radius;
}

// "0-4, 7, 9-10" for sorted frame indices.
std::string frame_list(const std::vector<int>& f) {
  std::string out;
  for (std::size_t i = 0; i < f.size();) {
    std::size_t j = i;
    while (j + 1 < f.size() && f[j + 1] == f[j] + 1) ++j;
    if (!out.empty()) out += ", ";
    out += j == i ? std::to_string(f[i]) : fmt::format("{}-{}", f[i], f[j]);
    i = j + 1;
  }
  return out;
}

double valid_area(const NematicField& nf) {
  const long n = long(std::count(nf.valid.begin(), nf.valid.end(), 1));
  return double(n) * nf.grid.h * nf.grid.h;
}

}  // namespace

namespace {
constexpr double kZ95 = 1.959963984540054;  // the standard normal's 97.5 % quantile
}  // namespace

std::array<double, 2> wilson_interval(long k, long n, double z) {
  if (n <= 0) return {io::kNaN, io::kNaN};
  const double nn = double(n), p = double(k) / nn, z2 = z * z;
  const double centre = (p + z2 / (2 * nn)) / (1 + z2 / nn);
  const double half = z / (1 + z2 / nn) * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

TrackingTables tracking_tables(const DefectTracking& tr, const std::vector<double>& times, int persistent_frames) {
  TrackingTables out;
  out.defects = io::Table({"frame", "x", "y", "charge", "axis", "track"});
  out.tracks = io::Table({"track", "charge", "first_frame", "last_frame", "n_frames", "duration", "mean_speed",
                          "mean_vx", "mean_vy", "created", "annihilated"});
  out.steps = io::Table({"frame", "time", "track", "charge", "vx", "vy", "speed", "motion_angle"});
  out.events = io::Table({"frame", "time", "kind", "x", "y", "track_plus", "track_minus", "distance"});
  long n_plus = 0, n_minus = 0;
  for (const TrackedDefect& d : tr.defects) {
    out.defects.add_row({std::int64_t(d.frame), d.defect.position[0], d.defect.position[1], d.defect.charge,
                         finite_or_nan(d.defect.axis), std::int64_t(d.track)});
    if (d.defect.charge == 0.5) ++n_plus;
    if (d.defect.charge == -0.5) ++n_minus;
  }
  std::vector<char> created(tr.tracks.size(), 0), annihilated(tr.tracks.size(), 0);
  for (const DefectEvent& e : tr.events) {
    const bool c = e.kind == DefectEvent::Kind::creation;
    (c ? created : annihilated)[std::size_t(e.track_plus)] = 1;
    (c ? created : annihilated)[std::size_t(e.track_minus)] = 1;
    out.events.add_row({std::int64_t(e.frame), e.time, std::string(c ? "creation" : "annihilation"), e.position[0],
                        e.position[1], std::int64_t(e.track_plus), std::int64_t(e.track_minus), e.distance});
  }
  std::vector<double> speed_sum(tr.tracks.size(), 0), vx_sum(tr.tracks.size(), 0), vy_sum(tr.tracks.size(), 0);
  std::vector<long> n_steps(tr.tracks.size(), 0);
  double sp_plus = 0, sp_minus = 0, cos_plus = 0;
  long ns_plus = 0, ns_minus = 0, n_angle_plus = 0, n_head_first = 0;
  // The same for the steps of persistent tracks (at least persistent_frames detections).
  double sp_pers = 0;
  long ns_pers = 0, n_angle_pers = 0, n_head_pers = 0;
  for (const DefectStep& st : tr.steps) {
    const double sp = std::hypot(st.velocity[0], st.velocity[1]);
    out.steps.add_row({std::int64_t(st.frame), st.time, std::int64_t(st.track), st.charge, st.velocity[0],
                       st.velocity[1], sp, finite_or_nan(st.motion_angle)});
    const std::size_t t = std::size_t(st.track);
    speed_sum[t] += sp, vx_sum[t] += st.velocity[0], vy_sum[t] += st.velocity[1], n_steps[t]++;
    if (st.charge == 0.5) {
      const bool persistent = tr.tracks[t].n_frames >= persistent_frames;
      sp_plus += sp, ++ns_plus;
      if (persistent) sp_pers += sp, ++ns_pers;
      if (std::isfinite(st.motion_angle)) {
        const double c = std::cos(st.motion_angle);
        cos_plus += c, ++n_angle_plus;
        n_head_first += c > 0;
        if (persistent) ++n_angle_pers, n_head_pers += c > 0;
      }
    }
    if (st.charge == -0.5) sp_minus += sp, ++ns_minus;
  }
  for (const DefectTrack& t : tr.tracks) {
    const std::size_t i = std::size_t(t.id);
    const double n = double(n_steps[i]);
    out.tracks.add_row({std::int64_t(t.id), t.charge, std::int64_t(t.first_frame), std::int64_t(t.last_frame),
                        std::int64_t(t.n_frames), times[std::size_t(t.last_frame)] - times[std::size_t(t.first_frame)],
                        n > 0 ? speed_sum[i] / n : io::kNaN, n > 0 ? vx_sum[i] / n : io::kNaN,
                        n > 0 ? vy_sum[i] / n : io::kNaN, std::int64_t(created[i]), std::int64_t(annihilated[i])});
  }
  nlohmann::json& s = out.summary;
  s["n_plus"] = n_plus;
  s["n_minus"] = n_minus;
  s["n_creations"] = tr.n_creations();
  s["n_annihilations"] = tr.n_annihilations();
  s["mean_speed_plus"] = ns_plus > 0 ? sp_plus / double(ns_plus) : io::kNaN;
  s["mean_speed_minus"] = ns_minus > 0 ? sp_minus / double(ns_minus) : io::kNaN;
  // Head-first (|motion_angle| < pi/2) against tail-first motion of the +1/2.
  s["head_first_fraction_plus"] = n_angle_plus > 0 ? double(n_head_first) / double(n_angle_plus) : io::kNaN;
  const auto ci = wilson_interval(n_head_first, n_angle_plus, kZ95);
  s["head_first_fraction_plus_ci"] = {ci[0], ci[1]};
  s["mean_cos_motion_plus"] = n_angle_plus > 0 ? cos_plus / double(n_angle_plus) : io::kNaN;
  s["persistent_frames"] = persistent_frames;
  s["n_steps_plus_persistent"] = ns_pers;
  s["mean_speed_plus_persistent"] = ns_pers > 0 ? sp_pers / double(ns_pers) : io::kNaN;
  s["head_first_fraction_plus_persistent"] = n_angle_pers > 0 ? double(n_head_pers) / double(n_angle_pers) : io::kNaN;
  const auto ci_p = wilson_interval(n_head_pers, n_angle_pers, kZ95);
  s["head_first_fraction_plus_persistent_ci"] = {ci_p[0], ci_p[1]};
  s["n_steps_plus"] = ns_plus;
  s["n_steps_minus"] = ns_minus;
  s["n_tracks"] = tr.tracks.size();
  return out;
}

namespace {

// Detection on every frame's nematic field, then tracking, the tables and the
// summary keys that do not depend on where the field came from.
class DefectCollector {
 public:
  explicit DefectCollector(const DefectAnalysisOptions& opts) : opts_(opts) {
    res.defects = io::Table({"frame", "x", "y", "charge", "axis", "track"});
    res.tracks = io::Table({"track", "charge", "first_frame", "last_frame", "n_frames", "duration", "mean_speed",
                            "mean_vx", "mean_vy", "created", "annihilated"});
    res.steps = io::Table({"frame", "time", "track", "charge", "vx", "vy", "speed", "motion_angle"});
    res.events = io::Table({"frame", "time", "kind", "x", "y", "track_plus", "track_minus", "distance"});
    res.director = io::Table({"x", "y", "angle", "order"});
    res.contours = io::Table({"frame", "label", "loop", "x", "y"});
  }

  void add(int k, const NematicField& nf, double time) {
    if (k == 0) grid_ = nf.grid;
    area_sum_ += valid_area(nf);
    covered_sum_ += nf.covered_fraction;
    valid_sum_ += nf.valid_fraction;
    if (nf.valid_fraction == 0) {
      empty_frames.push_back(k);
    } else if (nf.valid_fraction < kWarnValidFraction) {
      partial_frames.push_back(k);
      partial_valid_sum += nf.valid_fraction;
    }
    const DefectMethod other =
        opts_.method == DefectMethod::degenerate ? DefectMethod::winding : DefectMethod::degenerate;
    std::vector<Defect> d = find_defects(nf, opts_.method, opts_.detect);
    const std::vector<Defect> d2 = find_defects(nf, other, opts_.detect);
    // Both methods see the same plaquettes; a half-diagonal apart is the same defect.
    unmatched_ += count_unmatched(d, d2, nf.grid, 0.75 * nf.grid.h);
    for (const Defect& x : d)
      if (std::abs(x.charge) != 0.5) ++n_other_;
    per_frame_.push_back(std::move(d));
    times_.push_back(time);
  }

  // director.csv of the figure frame, sampled every `spacing`.
  void director(const NematicField& nf, double spacing) {
    const io::Grid& g = nf.grid;
    const int stride = std::max(1, int(std::lround(spacing / g.h)));
    for (int iy = stride / 2; iy < g.ny; iy += stride)
      for (int ix = stride / 2; ix < g.nx; ix += stride) {
        const std::size_t q = std::size_t(iy) * g.nx + ix;
        if (!nf.valid[q]) continue;
        res.director.add_row({ix * g.h, iy * g.h, nf.director(ix, iy), std::hypot(nf.s11[q], nf.s12[q])});
      }
  }

  // Tracking with lengths defaulting to `scale` (R) and 2 scale; the tables
  // and the common summary keys.
  void finish(double scale, const std::string& input, int figure_frame) {
    TrackingOptions topt;
    topt.max_displacement = or_default(opts_.max_displacement, scale);
    topt.memory = opts_.memory;
    topt.pair_distance = or_default(opts_.pair_distance, 2 * scale);
    const DefectTracking tr = track_defects(per_frame_, times_, grid_, topt);
    TrackingTables tt = tracking_tables(tr, times_, opts_.persistent_frames);
    res.defects = std::move(tt.defects);
    res.tracks = std::move(tt.tracks);
    res.steps = std::move(tt.steps);
    res.events = std::move(tt.events);

    const int nf = n_frames();
    const double area = area_sum_ / nf;
    const double duration = times_.back() - times_.front();
    nlohmann::json& s = res.summary;
    s["schema"] = kDefectAnalysisSchema;
    s["input"] = input;
    s["n_frames"] = nf;
    s["grid"] = grid_json(grid_);
    s["method"] = opts_.method == DefectMethod::degenerate ? "degenerate" : "winding";
    for (auto it = tt.summary.begin(); it != tt.summary.end(); ++it) s[it.key()] = it.value();
    const long n_plus = tt.summary["n_plus"], n_minus = tt.summary["n_minus"];
    s["n_other_charge"] = n_other_;
    s["mean_n_plus"] = double(n_plus) / nf;
    s["mean_n_minus"] = double(n_minus) / nf;
    s["area"] = area;
    s["defect_density"] = area > 0 ? double(n_plus + n_minus) / nf / area : io::kNaN;
    s["defect_density_plus"] = area > 0 ? double(n_plus) / nf / area : io::kNaN;
    s["defect_density_minus"] = area > 0 ? double(n_minus) / nf / area : io::kNaN;
    s["duration"] = duration;
    s["creation_rate"] = duration > 0 && area > 0 ? tr.n_creations() / (area * duration) : io::kNaN;
    s["annihilation_rate"] = duration > 0 && area > 0 ? tr.n_annihilations() / (area * duration) : io::kNaN;
    s["methods_unmatched"] = unmatched_;
    s["covered_fraction"] = covered_sum_ / nf;
    s["valid_fraction"] = valid_sum_ / nf;
    s["max_displacement"] = topt.max_displacement;
    s["memory"] = topt.memory;
    s["pair_distance"] = topt.pair_distance;
    s["figure_frame"] = figure_frame;
    s["axis_convention"] =
        "radians from +x toward +y in the frame of x, y; +1/2: toward the head (-div Q); "
        "-1/2: one arm, in [0, 2pi/3)";
  }

  int n_frames() const { return int(per_frame_.size()); }
  double covered_mean() const { return covered_sum_ / n_frames(); }

  DefectAnalysisResult res;
  std::vector<int> empty_frames, partial_frames;
  double partial_valid_sum = 0;

 private:
  const DefectAnalysisOptions& opts_;
  std::vector<std::vector<Defect>> per_frame_;
  std::vector<double> times_;
  io::Grid grid_;
  double area_sum_ = 0, covered_sum_ = 0, valid_sum_ = 0;
  long unmatched_ = 0, n_other_ = 0;
};

}  // namespace

DefectAnalysisResult analyze_defects(const io::FrameSource& source, const DefectAnalysisOptions& opts) {
  if (source.n_frames() < 1) throw InputError("no frames in " + source.description());
  DefectCollector col(opts);
  CellStream stream(source);
  const bool is_image = !source.is_simulation();
  const int figure_frame = opts.figure_frame == kLastFrame ? stream.n() - 1 : opts.figure_frame;
  double radius = 0, coarse = 0;
  NematicOptions nopt = opts.nematic;
  for (int k = 0; k < stream.n(); ++k) {
    FrameCells fc;
    const io::Frame f = stream.frame(k, fc);
    if (k == 0) {
      radius = first_frame_radius(f, fc);
      nopt.coarse_length = or_default(nopt.coarse_length, radius);
      coarse = nopt.coarse_length;
    }
    const NematicField nf = nematic_field(f, fc.shapes, nopt, is_image);
    col.add(k, nf, f.time);
    if (k == figure_frame) {
      col.director(nf, or_default(opts.director_spacing, 0.5 * radius));
      for (std::size_t c = 0; c < fc.shapes.size(); ++c) {
        int loop = 0;
        for (const Contour& ct : fc.shapes[c].contours) {
          for (const Vec2& p : ct)
            col.res.contours.add_row(
                {std::int64_t(k), std::int64_t(fc.shapes[c].geometry.label), std::int64_t(loop), p[0], p[1]});
          ++loop;
        }
      }
    }
  }
  col.finish(radius, source.description(), figure_frame);
  DefectAnalysisResult& res = col.res;
  const int nf = col.n_frames();
  if (!col.empty_frames.empty())
    res.warnings.push_back(
        fmt::format("frames {} ({} of {}): no point of the image has a coarse-grained cell coverage of at "
                    "least {} (cells cover {:.1f} % of the image on average), so no defect could be "
                    "detected there; the cells are too sparse for a nematic field at --coarse-length {} "
                    "(a larger one, or a lower --min-coverage, may do)",
                    frame_list(col.empty_frames), col.empty_frames.size(), nf, nopt.min_coverage,
                    100 * col.covered_mean(), coarse));
  if (!col.partial_frames.empty())
    res.warnings.push_back(
        fmt::format("frames {} ({} of {}): defects searched on only {:.1f} % of the image on average; the "
                    "rest has a coarse-grained cell coverage below {} (empty background or sparse cells)",
                    frame_list(col.partial_frames), col.partial_frames.size(), nf,
                    100 * col.partial_valid_sum / double(col.partial_frames.size()), nopt.min_coverage));
  nlohmann::json& s = res.summary;
  s["orientation"] = orientation_name(OrientationMethod::cell_shape);
  s["mean_cell_radius"] = radius;
  s["coarse_length"] = coarse;
  s["min_coverage"] = nopt.min_coverage;
  s["warnings"] = res.warnings;
  return std::move(col.res);
}

DefectAnalysisResult analyze_image_defects(const io::GreySource& image, const io::GreySource* weight,
                                           const DefectAnalysisOptions& opts) {
  const int n = image.n_frames();
  if (n < 1) throw InputError("no frames in " + image.description());
  const ImageOrientationOptions& io_opts = opts.image;
  if (io_opts.method == OrientationMethod::cell_shape)
    throw Error("analyze_image_defects: the orientation must come from the image", ExitCode::internal);
  const bool st = io_opts.method == OrientationMethod::structure_tensor;
  if (weight && st)
    throw Error(
        "--weight is for --orientation angle-map (the structure tensor weighs every "
        "point by its energy tr J)");
  if (weight && weight->n_frames() != 1 && weight->n_frames() != n)
    throw InputError(
        fmt::format("the weight image {} has {} frames, the angle map {} {}; give "
                    "one weight frame for all, or one per frame",
                    weight->name(), weight->n_frames(), image.name(), n));
  const double h = image.pixel_size();
  DefectCollector col(opts);
  const int figure_frame = opts.figure_frame == kLastFrame ? n - 1 : opts.figure_frame;
  ImageOrientationOptions r;
  double angle_max = 0;  // largest |angle| of an angle map, for the unit check
  io::GreyImage w0;
  if (weight && weight->n_frames() == 1) w0 = weight->read(0);
  for (int k = 0; k < n; ++k) {
    const io::GreyImage img = image.read(k);
    if (k == 0) r = resolve(io_opts, h, img.nx, img.ny);
    const std::string where = n > 1 ? fmt::format("{} frame {}", image.name(), k) : image.name();
    NematicField nf;
    if (st) {
      nf = structure_tensor_field(structure_tensor(img, h, r.gradient_sigma, r.sigma, where), r.sigma, r.min_weight);
    } else {
      io::GreyImage wk;
      const io::GreyImage* wp = nullptr;
      std::string wwhere;
      if (weight) {
        if (weight->n_frames() == 1) {
          wp = &w0;
          wwhere = weight->name();
        } else {
          wk = weight->read(k);
          wp = &wk;
          wwhere = fmt::format("{} frame {}", weight->name(), k);
        }
      }
      nf = angle_map_field(img, wp, h, r, where, wwhere);
      for (double a : img.values)
        if (std::isfinite(a)) angle_max = std::max(angle_max, std::abs(a));
    }
    col.add(k, nf, image.time(k));
    if (k == figure_frame) col.director(nf, or_default(opts.director_spacing, 0.5 * r.sigma));
  }
  const double scale = r.sigma > 0 ? r.sigma : kDefaultSigmaPixels * h;
  col.finish(scale, image.description(), figure_frame);
  DefectAnalysisResult& res = col.res;
  const std::string what = st ? "an energy tr J (structure tensor)" : "a coarse-grained weight (angle map)";
  if (!col.empty_frames.empty())
    res.warnings.push_back(
        fmt::format("frames {} ({} of {}): no point of the image has {} of at least {} times its mean "
                    "(a uniform image?), so no defect could be detected there",
                    frame_list(col.empty_frames), col.empty_frames.size(), n, what, r.min_weight));
  if (!col.partial_frames.empty())
    res.warnings.push_back(
        fmt::format("frames {} ({} of {}): defects searched on only {:.1f} % of the image on average; the "
                    "rest has {} below {} times its mean (--min-weight)",
                    frame_list(col.partial_frames), col.partial_frames.size(), n,
                    100 * col.partial_valid_sum / double(col.partial_frames.size()), what, r.min_weight));
  if (!st && r.angle_unit == AngleUnit::degrees && angle_max > 0 && angle_max <= M_PI)
    res.warnings.push_back(
        fmt::format("every angle of {} is within +-{:.3g} degrees although --angle-unit deg was given: is "
                    "the map in radians?",
                    image.name(), angle_max));
  nlohmann::json& s = res.summary;
  s["orientation"] = orientation_name(r.method);
  s["sigma"] = r.sigma;
  if (st) s["gradient_sigma"] = r.gradient_sigma;
  if (!st) {
    s["angle_unit"] = r.angle_unit == AngleUnit::degrees ? "deg" : "rad";
    s["angle_direction"] = r.angle_direction == AngleDirection::counterclockwise ? "ccw" : "cw";
    s["weight"] = weight ? weight->description() : std::string("none");
  }
  s["min_weight"] = r.min_weight;
  // The keys of the cell-shape analysis: no cells here.
  s["mean_cell_radius"] = io::kNaN;
  s["coarse_length"] = r.sigma;
  s["min_coverage"] = io::kNaN;
  s["warnings"] = res.warnings;
  return std::move(col.res);
}

FlowAnalysisResult analyze_flow(const io::FrameSource& source, const FlowAnalysisOptions& opts) {
  if (source.n_frames() < 1) throw InputError("no frames in " + source.description());
  FlowAnalysisResult res;
  res.correlation = io::Table({"r", "C"});
  res.frames = io::Table({"frame", "time", "rms_velocity", "rms_vorticity", "n_defects_plus"});
  CellStream stream(source);
  const bool is_image = !source.is_simulation();
  VelocityScales sc;
  NematicOptions nopt = opts.nematic;
  std::unique_ptr<RadialCorrelation> corr;
  StrainAverager strain(opts.strain_box, opts.strain_n);
  int used = 0;
  for (int k = 0; k < stream.n(); ++k) {
    FrameCells fc;
    const io::Frame f = stream.frame(k, fc);
    if (k == 0) {
      sc = velocity_scales(f, fc, opts.spacing);
      corr = std::make_unique<RadialCorrelation>(or_default(opts.correlation_dr, sc.sampling.h));
      nopt.coarse_length = or_default(nopt.coarse_length, sc.radius);
    }
    if (!any_velocity(fc)) continue;
    const VectorField v = interpolate_velocity(f.grid, sc.sampling, fc.centres, fc.velocities, f.allowed);
    const std::vector<double> w = vorticity(v);
    corr->add(w, sc.sampling);
    const NematicField nf = nematic_field(f, fc.shapes, nopt, is_image);
    const std::vector<Defect> defects = find_defects(nf, DefectMethod::degenerate, opts.detect);
    const int n_plus = strain.add(strain_rate(v), defects);
    double sv = 0, sw = 0;
    long nv = 0, nw = 0;
    for (std::size_t i = 0; i < v.vx.size(); ++i) {
      if (std::isfinite(v.vx[i]) && std::isfinite(v.vy[i])) sv += v.vx[i] * v.vx[i] + v.vy[i] * v.vy[i], ++nv;
      if (std::isfinite(w[i])) sw += w[i] * w[i], ++nw;
    }
    res.frames.add_row({std::int64_t(k), f.time, nv ? std::sqrt(sv / nv) : io::kNaN, nw ? std::sqrt(sw / nw) : io::kNaN,
                        std::int64_t(n_plus)});
    ++used;
  }
  double rmin = io::kNaN;
  if (corr && corr->n_fields() > 0) {
    const std::vector<double> r = corr->r(), c = corr->normalised();
    for (std::size_t i = 0; i < r.size(); ++i) res.correlation.add_row({r[i], c[i]});
    rmin = first_minimum(r, c);
  }
  res.strain = strain.result();
  nlohmann::json& s = res.summary;
  velocity_summary(s, kFlowAnalysisSchema, source, used, sc);
  s["coarse_length"] = nopt.coarse_length;
  s["correlation_dr"] = corr ? corr->dr() : io::kNaN;
  s["vorticity_min_r"] = rmin;
  s["strain_box"] = opts.strain_box;
  s["strain_n"] = opts.strain_n;
  s["n_defects_in_strain_average"] = res.strain.n_defects;
  // Signature at the head: mean E_yy over the half box ahead of the core on the axis strip.
  double head = 0;
  long nh = 0;
  const int n = res.strain.n;
  for (int j = n / 2; j < n; ++j)
    for (int i = n / 2 - 1; i <= n / 2; ++i) {
      const double e = res.strain.eyy[std::size_t(j) * n + std::size_t(std::max(0, i))];
      if (std::isfinite(e)) head += e, ++nh;
    }
  s["E_yy_head"] = nh ? head / nh : io::kNaN;
  return res;
}

ConfinementResult analyze_confinement(const io::FrameSource& source, const ConfinementOptions& opts) {
  if (source.n_frames() < 1) throw InputError("no frames in " + source.description());
  ConfinementResult res;
  res.kymograph = io::Table({"frame", "time", "r", "v_r", "v_theta", "n"});
  res.rotation = io::Table({"frame", "time", "angular_velocity", "rigid_fraction"});
  res.profile = io::Table({"r", "v_r", "v_theta", "positive_fraction", "n_frames"});
  CellStream stream(source);
  VelocityScales sc;
  Vec2 centre = opts.centre;
  std::unique_ptr<KymographBuilder> kymo;
  double omega_sum = 0, omega_abs_sum = 0, rigid_sum = 0;
  long omega_n = 0, rigid_n = 0;
  std::vector<int> q_interior;
  long n_wall = 0;
  CellAnalysisOptions copts;
  for (int k = 0; k < stream.n(); ++k) {
    FrameCells fc;
    const io::Frame f = stream.frame(k, fc);
    if (k == 0) {
      sc = velocity_scales(f, fc, opts.spacing);
      if (std::isnan(centre[0]) || std::isnan(centre[1])) {
        centre = {0.5 * (f.grid.nx - 1) * f.grid.h, 0.5 * (f.grid.ny - 1) * f.grid.h};
        if (!f.allowed.empty()) {
          double sx = 0, sy = 0, n = 0;
          for (int iy = 0; iy < f.grid.ny; ++iy)
            for (int ix = 0; ix < f.grid.nx; ++ix)
              if (f.allowed[std::size_t(iy) * f.grid.nx + ix]) sx += ix, sy += iy, n += 1;
          if (n > 0) centre = {sx / n * f.grid.h, sy / n * f.grid.h};
        }
      }
      double rmax = 0;
      for (int iy = 0; iy < f.grid.ny; ++iy)
        for (int ix = 0; ix < f.grid.nx; ++ix) {
          if (!f.allowed.empty() && !f.allowed[std::size_t(iy) * f.grid.nx + ix]) continue;
          const Vec2 d = displacement(centre, {ix * f.grid.h, iy * f.grid.h}, f.grid);
          rmax = std::max(rmax, std::hypot(d[0], d[1]));
        }
      kymo = std::make_unique<KymographBuilder>(centre, or_default(opts.dr, 0.5 * sc.radius), rmax + 1e-9);
    }
    // Coordination without the cells touching the wall (or the image border).
    const FrameAnalysis fa = analyze_frame(f, copts);
    for (std::size_t c = 0; c < fa.shapes.size(); ++c) {
      if (fa.shapes[c].geometry.on_border) {
        ++n_wall;
        continue;
      }
      q_interior.push_back(int(fa.topology.neighbours[c].size()));
    }
    if (!any_velocity(fc)) continue;
    const VectorField v = interpolate_velocity(f.grid, sc.sampling, fc.centres, fc.velocities, f.allowed);
    kymo->add(v, f.time);
    const KymographRow& row = kymo->result().rows.back();
    for (std::size_t b = 0; b < row.n.size(); ++b)
      res.kymograph.add_row(
          {std::int64_t(k), f.time, kymo->result().r[b], row.v_r[b], row.v_theta[b], std::int64_t(row.n[b])});
    const double om = angular_velocity(fc.centres, fc.velocities, centre, f.grid);
    const double rigid = rigid_rotation_fraction(fc.centres, fc.velocities, centre, f.grid);
    res.rotation.add_row({std::int64_t(k), f.time, om, rigid});
    if (std::isfinite(om)) omega_sum += om, omega_abs_sum += std::abs(om), ++omega_n;
    if (std::isfinite(rigid)) rigid_sum += rigid, ++rigid_n;
  }
  if (kymo) {
    const Kymograph& ky = kymo->result();
    for (std::size_t b = 0; b < ky.r.size(); ++b) {
      double vr = 0, vt = 0;
      long n = 0, positive = 0;
      for (const KymographRow& row : ky.rows) {
        if (row.n[b] == 0 || !std::isfinite(row.v_theta[b])) continue;
        vr += row.v_r[b];
        vt += row.v_theta[b];
        positive += row.v_theta[b] > 0;
        ++n;
      }
      res.profile.add_row({ky.r[b], n ? vr / double(n) : io::kNaN, n ? vt / double(n) : io::kNaN,
                           n ? double(positive) / double(n) : io::kNaN, std::int64_t(n)});
    }
  }
  nlohmann::json& s = res.summary;
  velocity_summary(s, kConfinementAnalysisSchema, source, omega_n, sc);
  s["centre"] = {centre[0], centre[1]};
  s["dr"] = kymo ? kymo->result().dr : io::kNaN;
  s["mean_angular_velocity"] = omega_n ? omega_sum / double(omega_n) : io::kNaN;
  s["mean_abs_angular_velocity"] = omega_n ? omega_abs_sum / double(omega_n) : io::kNaN;
  // |mean| / mean |Omega|: 1 when the monolayer turns one way in every frame.
  s["angular_velocity_persistence"] =
      omega_n && omega_abs_sum > 0 ? std::abs(omega_sum) / omega_abs_sum : io::kNaN;
  s["mean_rigid_rotation_fraction"] = rigid_n ? rigid_sum / double(rigid_n) : io::kNaN;
  s["n_wall_cells"] = n_wall;
  if (!q_interior.empty()) {
    const CoordinationStats cs = coordination_stats(q_interior);
    nlohmann::json pq = nlohmann::json::object();
    for (const auto& [q, p] : cs.P_q) pq[std::to_string(q)] = p;
    s["coordination_interior"] = {{"n", cs.n}, {"mean_q", cs.mean_q}, {"mu", cs.mu}, {"solid", cs.solid}, {"P_q", pq}};
  } else {
    s["coordination_interior"] = nullptr;
  }
  return res;
}

}  // namespace cellfield::analysis
