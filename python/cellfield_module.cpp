// The extension module cellfield._cellfield: the analysis library of
// `cellfield analyze cells` and `analyze defects`, and the trajectory reader,
// on NumPy arrays (docs/python.md). Tables come back as dicts of NumPy columns
// with the command line's column names; the package's __init__.py turns them
// into pandas DataFrames when pandas is importable.
#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/analysis/defect_flow.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/grey_source.hpp"
#include "cellfield/io/integer_types.hpp"
#include "cellfield/io/label_image.hpp"
#include "cellfield/io/table.hpp"
#include "cellfield/io/trajectory.hpp"
#include "input_options.hpp"

namespace py = pybind11;

namespace cellfield::io::detail {
// The label check of every image reader (io/src/image_readers.cpp).
std::uint32_t to_label(double v, const std::string& where);
}  // namespace cellfield::io::detail

namespace cellfield::python {

namespace {

// ------------------------------------------------------------ conversions --

// One column: int64 when every value is an integer, float64 when numbers
// (integers among doubles become doubles), an object array of str otherwise.
py::object column_array(const io::Table& t, std::size_t c) {
  const std::size_t n = t.n_rows();
  bool any_string = false, any_double = false;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& v = t.row(i)[c];
    if (std::holds_alternative<std::string>(v)) any_string = true;
    if (std::holds_alternative<double>(v)) any_double = true;
  }
  if (any_string) {
    py::list out;
    for (std::size_t i = 0; i < n; ++i) {
      const auto& v = t.row(i)[c];
      if (const auto* s = std::get_if<std::string>(&v))
        out.append(py::str(*s));
      else if (const auto* d = std::get_if<double>(&v))
        out.append(py::float_(*d));
      else
        out.append(py::int_(std::get<std::int64_t>(v)));
    }
    return py::module_::import("numpy").attr("array")(out, py::arg("dtype") = "object");
  }
  if (any_double || n == 0) {
    py::array_t<double> a{static_cast<py::ssize_t>(n)};
    auto w = a.mutable_unchecked<1>();
    for (std::size_t i = 0; i < n; ++i) {
      const auto& v = t.row(i)[c];
      w(py::ssize_t(i)) = std::holds_alternative<double>(v) ? std::get<double>(v) : double(std::get<std::int64_t>(v));
    }
    return std::move(a);
  }
  py::array_t<std::int64_t> a{static_cast<py::ssize_t>(n)};
  auto w = a.mutable_unchecked<1>();
  for (std::size_t i = 0; i < n; ++i) w(py::ssize_t(i)) = std::get<std::int64_t>(t.row(i)[c]);
  return std::move(a);
}

// A table as {column: array}, in the CSV's column order.
py::dict table_dict(const io::Table& t) {
  py::dict d;
  for (std::size_t c = 0; c < t.columns().size(); ++c) d[py::str(t.columns()[c])] = column_array(t, c);
  return d;
}

// JSON -> Python objects; NaN stays NaN (the summary.json file writes null).
py::object json_to_py(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& e : j) l.append(json_to_py(e));
      return std::move(l);
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = json_to_py(it.value());
      return std::move(d);
    }
    default:
      return py::none();
  }
}

// "0.65um" or 0.65 -> the text the command line would have been given.
std::string quantity_text(const py::object& q) {
  if (py::isinstance<py::str>(q)) return q.cast<std::string>();
  if (py::isinstance<py::bool_>(q) || !(py::isinstance<py::int_>(q) || py::isinstance<py::float_>(q)))
    throw Error(fmt::format("expected a number or a string such as '0.65um', got {}",
                            py::str(q.get_type().attr("__name__")).cast<std::string>()));
  return fmt::format("{}", q.cast<double>());
}

// ------------------------------------------------------------ array input --

// A 2-D (row, column) or 3-D (frame, row, column) NumPy array of any integer,
// bool or float dtype, read in place whatever its strides; `name` names it in
// messages ("labels", "image", "angles", "weight"), `dtype_hint` says what the
// dtype must be.
class ArrayFrames {
 public:
  ArrayFrames(py::array a, std::string name, const io::ImageOptions& opts, const char* dtype_hint)
      : array_(std::move(a)), name_(std::move(name)) {
    if (array_.ndim() != 2 && array_.ndim() != 3)
      throw InputError(
          fmt::format("{}: expected a 2-D (row, column) image or a 3-D (frame, row, column) stack, got a "
                      "{}-D array",
                      name_, array_.ndim()));
    const char kind = array_.dtype().kind();
    if (kind != 'u' && kind != 'i' && kind != 'b' && kind != 'f')
      throw InputError(
          fmt::format("{}: dtype {} is not {}", name_, py::str(array_.dtype()).cast<std::string>(), dtype_hint));
    if (kind == 'f' && array_.itemsize() != 4 && array_.itemsize() != 8)
      throw InputError(fmt::format("{}: dtype {} is not read (float32 and float64 are); convert it with "
                                   ".astype(numpy.float64)",
                                   name_, py::str(array_.dtype()).cast<std::string>()));
    nt_ = array_.ndim() == 3 ? int(array_.shape(0)) : 1;
    ny_ = int(array_.shape(array_.ndim() - 2));
    nx_ = int(array_.shape(array_.ndim() - 1));
    if (nt_ < 1 || nx_ < 1 || ny_ < 1)
      throw InputError(fmt::format("{}: empty array of shape ({})", name_, shape_text()));
    if (std::int64_t(nx_) * ny_ > opts.max_pixels)
      throw InputError(fmt::format("{}: frames of {}x{} = {} pixels exceed max_pixels = {} (about {} MiB to analyse)",
                                   name_, nx_, ny_, std::int64_t(nx_) * ny_, opts.max_pixels,
                                   std::int64_t(nx_) * ny_ * io::kImageBytesPerPixel >> 20));
    if (!(opts.pixel_size > 0) || !(opts.frame_interval > 0))
      throw Error(fmt::format("pixel_size and frame_interval must be positive (got {} and {})", opts.pixel_size,
                              opts.frame_interval));
  }

  int nt() const { return nt_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  bool stack() const { return array_.ndim() == 3; }
  const std::string& name() const { return name_; }

  // Frame t's values, row-major, through `store(index, value)`.
  template <class Store>
  void values(int t, Store store) const {
    const auto* base = static_cast<const char*>(array_.data());
    const py::ssize_t st = array_.ndim() == 3 ? array_.strides(0) : 0;
    const py::ssize_t sy = array_.strides(array_.ndim() - 2), sx = array_.strides(array_.ndim() - 1);
    const char kind = array_.dtype().kind();
    const py::ssize_t isz = array_.itemsize();
    for (int y = 0; y < ny_; ++y)
      for (int x = 0; x < nx_; ++x) store(std::size_t(y) * nx_ + x, value(base + st * t + sy * y + sx * x, kind, isz));
  }

 private:
  std::string shape_text() const {
    std::string s;
    for (py::ssize_t d = 0; d < array_.ndim(); ++d) s += (d ? ", " : "") + std::to_string(array_.shape(d));
    return s;
  }

  // An integer of `isz` bytes (1, 2, 4, else 8).
  template <bool Signed>
  static double integer(const char* p, py::ssize_t isz) {
    return io::with_integer_type<Signed>(std::size_t(isz),
                                         [p](auto t) { return double(*reinterpret_cast<const decltype(t)*>(p)); });
  }

  static double value(const char* p, char kind, py::ssize_t isz) {
    switch (kind) {
      case 'b':
        return *reinterpret_cast<const bool*>(p) ? 1.0 : 0.0;
      case 'u':
        return integer<false>(p, isz);
      case 'i':
        return integer<true>(p, isz);
      default:
        // (float32 or float64: the constructor refuses other widths)
        if (isz == 4) return *reinterpret_cast<const float*>(p);
        return *reinterpret_cast<const double*>(p);
    }
  }

  py::array array_;
  std::string name_;
  int nt_ = 1, nx_ = 0, ny_ = 0;
};

// Frames of a NumPy label array; every pixel value is checked like a label
// image's (non-negative integer below 2^32). The frame selection (every,
// first_frame, last_frame) is the command line's, applied on top
// (apps::input::select_frames).
class ArrayFrameSource final : public io::FrameSource {
 public:
  ArrayFrameSource(py::array a, const io::ImageOptions& opts)
      : frames_(std::move(a), "labels", opts, "a label type (integer, bool or float holding integers)"), opts_(opts) {}

  int n_frames() const override { return frames_.nt(); }

  io::Frame read(int t) const override {
    io::LabelImage img;
    img.nx = frames_.nx();
    img.ny = frames_.ny();
    img.labels.resize(std::size_t(img.nx) * img.ny);
    const std::string where = frames_.nt() > 1 || frames_.stack() ? fmt::format("labels frame {}", t) : "labels";
    frames_.values(t, [&](std::size_t i, double v) { img.labels[i] = io::detail::to_label(v, where); });
    if (opts_.skeleton || io::looks_like_skeleton(img)) img = io::skeleton_to_labels(img);
    io::Frame f = io::frame_from_labels(img, opts_, t, "labels");
    f.time = t * opts_.frame_interval;
    return f;
  }

  bool is_simulation() const override { return false; }

  std::string description() const override {
    return fmt::format("NumPy label array ({} frame{}, {}x{} pixels, pixel size {})", frames_.nt(),
                       frames_.nt() == 1 ? "" : "s", frames_.nx(), frames_.ny(), opts_.pixel_size);
  }

 private:
  ArrayFrames frames_;
  io::ImageOptions opts_;
};

// Frames of a NumPy array of pixel values (grey levels, angles, weights),
// taken as they are (the analysis checks them).
class ArrayGreySource final : public io::GreySource {
 public:
  ArrayGreySource(py::array a, std::string name, const io::ImageOptions& opts, int every)
      : frames_(std::move(a), std::move(name), opts, "a number type"), opts_(opts), every_(every) {}
  int n_frames() const override { return (frames_.nt() + every_ - 1) / every_; }
  io::GreyImage read(int k) const override {
    io::GreyImage img;
    img.nx = frames_.nx();
    img.ny = frames_.ny();
    img.values.resize(std::size_t(img.nx) * img.ny);
    frames_.values(k * every_, [&](std::size_t i, double v) { img.values[i] = v; });
    return img;
  }
  double time(int k) const override { return double(k) * every_ * opts_.frame_interval; }
  double pixel_size() const override { return opts_.pixel_size; }
  std::string name() const override { return frames_.name(); }
  std::string description() const override {
    return fmt::format("NumPy {} array ({} frame{}, {}x{} pixels, pixel size {})", frames_.name(), frames_.nt(),
                       frames_.nt() == 1 ? "" : "s", frames_.nx(), frames_.ny(), opts_.pixel_size);
  }

 private:
  ArrayFrames frames_;
  io::ImageOptions opts_;
  int every_ = 1;
};

// The common input arguments: an array, or a path the command line accepts
// (then opened exactly as the command line opens it).
struct Input {
  std::unique_ptr<io::FrameSource> source;
  nlohmann::json units;
  nlohmann::json selection;  // summary.json's frames_selected
  std::string name;          // as in the command line's messages
};

// every, first_frame, last_frame (the command line's --every, --first-frame,
// --last-frame; last -1 = the input's last).
struct Frames {
  int every = 1, first = 0, last = -1;
};

Frames frames_arg(int every, int first_frame, std::optional<int> last_frame) {
  if (every < 1) throw Error(fmt::format("every must be at least 1, got {}", every));
  if (first_frame < 0) throw Error(fmt::format("first_frame must be non-negative, got {}", first_frame));
  if (last_frame && *last_frame < 0) throw Error(fmt::format("last_frame must be non-negative, got {}", *last_frame));
  return {every, first_frame, last_frame ? *last_frame : -1};
}

Input open_input(const py::object& data, const py::object& pixel_size, const py::object& frame_interval, bool skeleton,
                 std::int64_t max_pixels, const Frames& frames) {
  const int every = frames.every;
  if (max_pixels < 1) throw Error(fmt::format("max_pixels must be positive, got {}", max_pixels));
  apps::input::InputOptions o;
  o.pixel_size = quantity_text(pixel_size);
  o.frame_interval = quantity_text(frame_interval);
  o.skeleton = skeleton;
  o.max_pixels = max_pixels;
  o.every = every;
  o.first_frame = frames.first;
  o.last_frame = frames.last;
  Input in;
  if (py::isinstance<py::str>(data) || py::hasattr(data, "__fspath__")) {
    o.input = py::str(py::module_::import("os").attr("fspath")(data)).cast<std::string>();
    in.source = apps::input::open_input(o);
    in.name = o.input;
  } else {
    // units_json checks both quantities (messages of --pixel-size / --frame-interval).
    (void)apps::input::units_json(o, false);
    io::ImageOptions img;
    img.pixel_size = std::stod(o.pixel_size);
    img.frame_interval = std::stod(o.frame_interval);
    img.skeleton = skeleton;
    img.max_pixels = max_pixels;
    py::array a = py::array::ensure(data);
    if (!a) throw InputError("labels: expected a NumPy array or a path");
    o.input = "labels";
    in.source = apps::input::select_frames(std::make_unique<ArrayFrameSource>(std::move(a), img), o);
    in.name = "labels";
  }
  in.selection = apps::input::selection_json(o);
  in.units = apps::input::units_json(o, in.source->is_simulation());
  return in;
}

double opt_length(const std::optional<double>& v, const char* name) {
  if (!v) return io::kNaN;
  if (!std::isfinite(*v) || *v < 0)
    throw Error(fmt::format("{} must be a finite non-negative number, got {}", name, *v));
  return *v;
}

// -------------------------------------------------------------- analyses --

py::dict analyze_cells(const py::object& data, const py::object& pixel_size, const py::object& frame_interval,
                       bool skeleton, std::int64_t max_pixels, int every, int first_frame,
                       std::optional<int> last_frame, std::optional<double> max_gap, std::optional<double> merge_length,
                       std::optional<double> min_contact, std::optional<double> min_exposed,
                       const std::string& rim_cells, const std::string& kgamma_variable, bool include_border,
                       std::optional<int> frame, std::vector<int> snapshots, const std::string& neighbours,
                       std::optional<double> min_interaction, std::optional<double> reach,
                       std::optional<double> max_void, std::optional<std::vector<double>> rosette_fractions) {
  Input in =
      open_input(data, pixel_size, frame_interval, skeleton, max_pixels, frames_arg(every, first_frame, last_frame));
  analysis::CellAnalysisOptions opts;
  if (rosette_fractions) opts.rosette_radius_fractions = *rosette_fractions;
  opts.topology.relation = analysis::parse_neighbour_relation(neighbours);
  if (min_interaction) {
    if (!(*min_interaction > 0 && *min_interaction < 1))
      throw Error(fmt::format("min_interaction must lie strictly between 0 and 1, got {}", *min_interaction));
    opts.topology.min_interaction = *min_interaction;
  }
  opts.topology.max_gap = opt_length(max_gap, "max_gap");
  opts.topology.reach = opt_length(reach, "reach");
  opts.topology.max_void = opt_length(max_void, "max_void");
  opts.topology.merge_length = opt_length(merge_length, "merge_length");
  opts.topology.min_contact = opt_length(min_contact, "min_contact");
  opts.topology.min_exposed = opt_length(min_exposed, "min_exposed");
  if (merge_length && !(*merge_length > 0))
    throw Error(fmt::format("merge_length must be positive, got {}", *merge_length));
  if (min_exposed && !(*min_exposed > 0))
    throw Error(fmt::format("min_exposed must be positive, got {}", *min_exposed));
  opts.rim = analysis::parse_rim_cells(rim_cells);
  opts.kgamma = analysis::parse_kgamma_variable(kgamma_variable);
  opts.include_border = include_border;
  const int n = in.source->n_frames();
  if (frame) {
    if (*frame < 0 || *frame >= n)
      throw Error(fmt::format("frame {} is beyond the {} frames of '{}'", *frame, n, in.name));
    opts.contour_frame = *frame;
  }
  for (int k : snapshots)
    if (k < 0 || k >= n) throw Error(fmt::format("snapshots: frame {} is beyond the {} frames of '{}'", k, n, in.name));
  opts.snapshot_frames = snapshots;

  analysis::CellAnalysisResult res;
  {
    py::gil_scoped_release nogil;
    res = analysis::analyze_cells(*in.source, opts);
  }
  res.summary["units"] = in.units;
  res.summary["frames_selected"] = in.selection;
  // As the command line writes it (where the phase fields of a simulation are).
  if (in.source->is_simulation() && io::is_cellfield_trajectory(in.name))
    res.summary["trajectory"] = {
        {"path", std::filesystem::absolute(in.name).string()}, {"every", every}, {"first", first_frame}};
  else
    res.summary["trajectory"] = nullptr;
  py::dict out;
  out["cells"] = table_dict(res.cells);
  out["vertices"] = table_dict(res.vertices);
  out["msd"] = table_dict(res.msd);
  out["tracks"] = table_dict(res.tracks);
  out["contours"] = table_dict(res.contours);
  out["frames"] = table_dict(res.frames);
  out["summary"] = json_to_py(res.summary);
  return out;
}

// The defect tracker's tables (of an analysis or of given detections) under
// the names of their CSV files.
template <class Tables>
py::dict tracking_dict(const Tables& r) {
  py::dict out;
  out["defects"] = table_dict(r.defects);
  out["tracks"] = table_dict(r.tracks);
  out["defect_steps"] = table_dict(r.steps);
  out["defect_events"] = table_dict(r.events);
  return out;
}

py::dict defect_result(analysis::DefectAnalysisResult& res, const nlohmann::json& units,
                       const nlohmann::json& selection) {
  res.summary["units"] = units;
  res.summary["frames_selected"] = selection;
  py::dict out = tracking_dict(res);
  out["director"] = table_dict(res.director);
  out["contours"] = table_dict(res.contours);
  out["summary"] = json_to_py(res.summary);
  out["warnings"] = py::cast(res.warnings);
  return out;
}

void tracking_options(analysis::DefectAnalysisOptions& opts, const std::string& method,
                      std::optional<double> max_displacement, int memory, std::optional<double> pair_distance,
                      int persistent_frames) {
  if (method != "degenerate" && method != "winding")
    throw Error(fmt::format("method '{}': expected degenerate or winding", method));
  opts.method = method == "winding" ? analysis::DefectMethod::winding : analysis::DefectMethod::degenerate;
  if (max_displacement && !(*max_displacement > 0))
    throw Error(fmt::format("max_displacement must be positive, got {}", *max_displacement));
  opts.max_displacement = max_displacement ? *max_displacement : io::kNaN;
  if (memory < 0) throw Error(fmt::format("memory must be non-negative, got {}", memory));
  opts.memory = memory;
  if (pair_distance && !(*pair_distance > 0))
    throw Error(fmt::format("pair_distance must be positive, got {}", *pair_distance));
  opts.pair_distance = pair_distance ? *pair_distance : io::kNaN;
  if (persistent_frames < 2)
    throw Error(fmt::format("persistent_frames must be at least 2, got {}", persistent_frames));
  opts.persistent_frames = persistent_frames;
}

// An image input: a path opened as the command line opens it, or an array.
std::unique_ptr<io::GreySource> grey_input(const py::object& data, const std::string& name, const io::ImageOptions& img,
                                           int every, const std::string& what) {
  if (py::isinstance<py::str>(data) || py::hasattr(data, "__fspath__"))
    return io::open_grey_source(py::str(py::module_::import("os").attr("fspath")(data)).cast<std::string>(), img, every,
                                what);
  py::array a = py::array::ensure(data);
  if (!a) throw InputError(name + ": expected a NumPy array or a path");
  return std::make_unique<ArrayGreySource>(std::move(a), name, img, every);
}

py::dict image_defects(const py::object& data, const py::object& pixel_size, const py::object& frame_interval,
                       std::int64_t max_pixels, int every, const std::string& method,
                       std::optional<double> max_displacement, int memory, std::optional<double> pair_distance,
                       int persistent_frames, std::optional<int> figure_frame, analysis::OrientationMethod om,
                       std::optional<double> sigma, std::optional<double> gradient_sigma,
                       std::optional<std::string> angle_unit, std::optional<std::string> angle_direction,
                       const py::object& weight, double min_weight) {
  if (every < 1) throw Error(fmt::format("every must be at least 1, got {}", every));
  if (max_pixels < 1) throw Error(fmt::format("max_pixels must be positive, got {}", max_pixels));
  const bool st = om == analysis::OrientationMethod::structure_tensor;
  if (st && (angle_unit || angle_direction || !weight.is_none()))
    throw Error("angle_unit, angle_direction and weight apply to orientation='angle-map' only");
  if (!st && gradient_sigma) throw Error("gradient_sigma applies to orientation='structure-tensor' only");
  apps::input::InputOptions o;
  o.pixel_size = quantity_text(pixel_size);
  o.frame_interval = quantity_text(frame_interval);
  o.max_pixels = max_pixels;
  o.every = every;
  const nlohmann::json units = apps::input::units_json(o, false);
  const io::ImageOptions img = apps::input::image_options(o);
  analysis::DefectAnalysisOptions opts;
  tracking_options(opts, method, max_displacement, memory, pair_distance, persistent_frames);
  opts.image.method = om;
  if (sigma && !(std::isfinite(*sigma) && *sigma >= 0))
    throw Error(fmt::format("sigma must be a finite non-negative number, got {}", *sigma));
  if (gradient_sigma && !(std::isfinite(*gradient_sigma) && *gradient_sigma >= 0))
    throw Error(fmt::format("gradient_sigma must be a finite non-negative number, got {}", *gradient_sigma));
  opts.image.sigma = sigma ? *sigma : io::kNaN;
  opts.image.gradient_sigma = gradient_sigma ? *gradient_sigma : io::kNaN;
  if (angle_unit) opts.image.angle_unit = analysis::parse_angle_unit(*angle_unit);
  if (angle_direction) opts.image.angle_direction = analysis::parse_angle_direction(*angle_direction);
  if (!(min_weight >= 0 && min_weight < 1))
    throw Error(fmt::format("min_weight must be in [0, 1), got {}", min_weight));
  opts.image.min_weight = min_weight;
  const auto image = grey_input(data, st ? "image" : "angles", img, every, st ? "grey-level image" : "angle map");
  std::unique_ptr<io::GreySource> w;
  if (!weight.is_none()) {
    w = grey_input(weight, "weight", img, 1, "weight image");
    if (w->n_frames() > 1 && every > 1) w = grey_input(weight, "weight", img, every, "weight image");
  }
  const int n = image->n_frames();
  if (figure_frame) {
    if (*figure_frame < 0 || *figure_frame >= n)
      throw Error(fmt::format("figure_frame {} is beyond the {} frames of {}", *figure_frame, n, image->name()));
    opts.figure_frame = *figure_frame;
  }
  analysis::DefectAnalysisResult res;
  {
    py::gil_scoped_release nogil;
    res = analysis::analyze_image_defects(*image, w.get(), opts);
  }
  return defect_result(res, units, apps::input::selection_json(o));
}

py::dict analyze_defects(const py::object& data, const py::object& pixel_size, const py::object& frame_interval,
                         bool skeleton, std::int64_t max_pixels, int every, int first_frame,
                         std::optional<int> last_frame, std::optional<double> coarse_length, double min_coverage,
                         const std::string& tensor, const std::string& method, std::optional<double> max_displacement,
                         int memory, std::optional<double> pair_distance, int persistent_frames,
                         std::optional<int> figure_frame, const std::string& orientation, std::optional<double> sigma,
                         std::optional<double> gradient_sigma, std::optional<std::string> angle_unit,
                         std::optional<std::string> angle_direction, const py::object& weight, double min_weight) {
  const analysis::OrientationMethod om = analysis::parse_orientation(orientation);
  if (om != analysis::OrientationMethod::cell_shape) {
    if (coarse_length || min_coverage != analysis::kDefaultMinCoverage || tensor != "auto" || skeleton)
      throw Error(
          fmt::format("coarse_length, min_coverage, tensor and skeleton apply to "
                      "orientation='cell-shape' only; with orientation='{}' the input is "
                      "the image itself",
                      orientation));
    if (first_frame != 0 || last_frame)
      throw Error(
          fmt::format("first_frame / last_frame: not available with orientation='{}' (use every)", orientation));
    return image_defects(data, pixel_size, frame_interval, max_pixels, every, method, max_displacement, memory,
                         pair_distance, persistent_frames, figure_frame, om, sigma, gradient_sigma, angle_unit,
                         angle_direction, weight, min_weight);
  }
  if (sigma || gradient_sigma || angle_unit || angle_direction || !weight.is_none() ||
      min_weight != analysis::kDefaultMinWeight)
    throw Error(
        "sigma, gradient_sigma, angle_unit, angle_direction, weight and min_weight apply "
        "to orientation='structure-tensor' or 'angle-map' (the director of the image "
        "itself); for cell shapes the smoothing is coarse_length");
  Input in =
      open_input(data, pixel_size, frame_interval, skeleton, max_pixels, frames_arg(every, first_frame, last_frame));
  analysis::DefectAnalysisOptions opts;
  if (coarse_length && !std::isfinite(*coarse_length))
    throw Error(fmt::format("coarse_length must be a finite number, got {}", *coarse_length));
  opts.nematic.coarse_length = opt_length(coarse_length, "coarse_length");
  if (!(min_coverage >= 0 && min_coverage <= 1))
    throw Error(fmt::format("min_coverage must be in [0, 1], got {}", min_coverage));
  opts.nematic.min_coverage = min_coverage;
  opts.nematic.tensor = analysis::parse_cell_tensor(tensor);
  tracking_options(opts, method, max_displacement, memory, pair_distance, persistent_frames);
  const int n = in.source->n_frames();
  if (figure_frame) {
    if (*figure_frame < 0 || *figure_frame >= n)
      throw Error(fmt::format("figure_frame {} is beyond the {} frames of '{}'", *figure_frame, n, in.name));
    opts.figure_frame = *figure_frame;
  }
  analysis::DefectAnalysisResult res;
  {
    py::gil_scoped_release nogil;
    res = analysis::analyze_defects(*in.source, opts);
  }
  return defect_result(res, in.units, in.selection);
}

template <class T>
py::array_t<T> array_2d(const std::vector<T>& v, int rows, int cols);

double opt_positive(const std::optional<double>& v, const char* name) {
  if (!v) return io::kNaN;
  if (!std::isfinite(*v) || !(*v > 0)) throw Error(fmt::format("{} must be a positive number, got {}", name, *v));
  return *v;
}

py::dict analyze_flow(const py::object& data, const py::object& pixel_size, const py::object& frame_interval,
                      bool skeleton, std::int64_t max_pixels, int every, int first_frame, std::optional<int> last_frame,
                      std::optional<double> spacing, std::optional<double> dr, double strain_box, int strain_points,
                      std::optional<double> coarse_length) {
  Input in =
      open_input(data, pixel_size, frame_interval, skeleton, max_pixels, frames_arg(every, first_frame, last_frame));
  analysis::FlowAnalysisOptions opts;
  opts.spacing = opt_positive(spacing, "spacing");
  opts.correlation_dr = opt_positive(dr, "dr");
  opts.strain_box = opt_positive(strain_box, "strain_box");
  if (strain_points < 2 || strain_points > 512)
    throw Error(fmt::format("strain_points must be in [2, 512], got {}", strain_points));
  opts.strain_n = strain_points;
  opts.nematic.coarse_length = opt_length(coarse_length, "coarse_length");
  analysis::FlowAnalysisResult res;
  {
    py::gil_scoped_release nogil;
    res = analysis::analyze_flow(*in.source, opts);
  }
  res.summary["units"] = in.units;
  res.summary["frames_selected"] = in.selection;
  const auto& m = res.strain;
  const io::Table map = analysis::strain_map_table(m);
  py::dict strain;
  strain["coord"] = py::array_t<double>(py::ssize_t(m.coord.size()), m.coord.data());
  strain["E_xy"] = array_2d(m.exy, m.n, m.n);
  strain["E_yy"] = array_2d(m.eyy, m.n, m.n);
  strain["E_xx"] = array_2d(m.exx, m.n, m.n);
  strain["n_defects"] = m.n_defects;
  py::dict out;
  out["vorticity_correlation"] = table_dict(res.correlation);
  out["flow_frames"] = table_dict(res.frames);
  out["strain_map"] = table_dict(map);
  out["strain"] = strain;
  out["summary"] = json_to_py(res.summary);
  return out;
}

py::dict analyze_confinement(const py::object& data, const py::object& pixel_size, const py::object& frame_interval,
                             bool skeleton, std::int64_t max_pixels, int every, int first_frame,
                             std::optional<int> last_frame, std::optional<std::pair<double, double>> center,
                             std::optional<double> dr, std::optional<double> spacing) {
  Input in =
      open_input(data, pixel_size, frame_interval, skeleton, max_pixels, frames_arg(every, first_frame, last_frame));
  analysis::ConfinementOptions opts;
  if (center) {
    if (!std::isfinite(center->first) || !std::isfinite(center->second))
      throw Error(fmt::format("center ({}, {}): expected finite X, Y in length units", center->first, center->second));
    opts.centre = {center->first, center->second};
  }
  opts.dr = opt_positive(dr, "dr");
  opts.spacing = opt_positive(spacing, "spacing");
  analysis::ConfinementResult res;
  {
    py::gil_scoped_release nogil;
    res = analysis::analyze_confinement(*in.source, opts);
  }
  res.summary["units"] = in.units;
  res.summary["frames_selected"] = in.selection;
  py::dict out;
  out["kymograph"] = table_dict(res.kymograph);
  out["angular_velocity"] = table_dict(res.rotation);
  out["radial_profile"] = table_dict(res.profile);
  out["summary"] = json_to_py(res.summary);
  return out;
}

// Defects of a nematic field given on a grid (S11, S12 row-major (y, x)): the
// detectors of `analyze defects` on a user's own field.
py::dict find_defects(py::array_t<double, py::array::c_style | py::array::forcecast> s11,
                      py::array_t<double, py::array::c_style | py::array::forcecast> s12, double h, bool periodic,
                      const std::string& method, std::optional<double> probe_radius,
                      std::optional<py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>> valid) {
  if (s11.ndim() != 2 || s12.ndim() != 2 || s11.shape(0) != s12.shape(0) || s11.shape(1) != s12.shape(1))
    throw InputError("s11, s12: expected two 2-D (row = y, column = x) arrays of the same shape");
  if (s11.shape(0) < 2 || s11.shape(1) < 2) throw InputError("s11, s12: need at least 2 x 2 points");
  if (!(h > 0) || !std::isfinite(h)) throw Error(fmt::format("h must be a positive number, got {}", h));
  if (method != "degenerate" && method != "winding")
    throw Error(fmt::format("method '{}': expected degenerate or winding", method));
  analysis::NematicField f;
  f.grid.ny = int(s11.shape(0));
  f.grid.nx = int(s11.shape(1));
  f.grid.h = h;
  f.grid.periodic = periodic;
  const std::size_t n = std::size_t(f.grid.size());
  f.s11.assign(s11.data(), s11.data() + n);
  f.s12.assign(s12.data(), s12.data() + n);
  for (std::size_t k = 0; k < n; ++k)
    if (!std::isfinite(f.s11[k]) || !std::isfinite(f.s12[k]))
      throw InputError(
          fmt::format("s11, s12: non-finite value at row {}, column {} (mark such points "
                      "invalid with `valid` and give them any finite value)",
                      k / f.grid.nx, k % f.grid.nx));
  f.coverage.assign(n, 1.0);
  f.valid.assign(n, 1);
  if (valid) {
    if (valid->ndim() != 2 || valid->shape(0) != s11.shape(0) || valid->shape(1) != s11.shape(1))
      throw InputError("valid: expected a 2-D array of the shape of s11");
    for (std::size_t k = 0; k < n; ++k) f.valid[k] = valid->data()[k] != 0;
  }
  long nv = 0;
  for (auto v : f.valid) nv += v;
  f.valid_fraction = double(nv) / double(n);
  f.covered_fraction = 1.0;
  f.coarse_length = 0;
  analysis::DefectOptions det;
  det.probe_radius = opt_positive(probe_radius, "probe_radius");
  std::vector<analysis::Defect> d;
  {
    py::gil_scoped_release nogil;
    d = analysis::find_defects(
        f, method == "winding" ? analysis::DefectMethod::winding : analysis::DefectMethod::degenerate, det);
  }
  io::Table t({"x", "y", "charge", "axis", "delta", "ix", "iy"});
  for (const auto& e : d)
    t.add_row({e.position[0], e.position[1], e.charge, e.axis, e.delta, std::int64_t(e.ix), std::int64_t(e.iy)});
  return table_dict(t);
}

// Tracking of detections given by the user (frame, x, y, charge, axis
// columns): the tracker and the tables of `analyze defects`.
py::dict track_defects(py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> frame,
                       py::array_t<double, py::array::c_style | py::array::forcecast> x,
                       py::array_t<double, py::array::c_style | py::array::forcecast> y,
                       py::array_t<double, py::array::c_style | py::array::forcecast> charge,
                       std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>> axis,
                       std::optional<std::vector<double>> times, double frame_interval, bool periodic,
                       std::optional<std::pair<int, int>> shape, double h, double max_displacement, int memory,
                       std::optional<double> pair_distance, std::optional<int> n_frames, int persistent_frames) {
  const py::ssize_t n = frame.size();
  if (frame.ndim() != 1 || x.ndim() != 1 || y.ndim() != 1 || charge.ndim() != 1 || x.size() != n || y.size() != n ||
      charge.size() != n || (axis && (axis->ndim() != 1 || axis->size() != n)))
    throw InputError("defects: frame, x, y, charge (and axis) must be 1-D columns of the same length");
  if (!(std::isfinite(max_displacement) && max_displacement > 0))
    throw Error(fmt::format("max_displacement must be a positive number, got {}", max_displacement));
  if (memory < 0) throw Error(fmt::format("memory must be non-negative, got {}", memory));
  if (persistent_frames < 2)
    throw Error(fmt::format("persistent_frames must be at least 2, got {}", persistent_frames));
  const double pair = pair_distance ? *pair_distance : 2 * max_displacement;
  if (!(std::isfinite(pair) && pair > 0))
    throw Error(fmt::format("pair_distance must be a positive number, got {}", pair));
  if (!(std::isfinite(frame_interval) && frame_interval > 0))
    throw Error(fmt::format("frame_interval must be a positive number, got {}", frame_interval));
  std::int64_t last = -1;
  for (py::ssize_t i = 0; i < n; ++i) {
    const std::int64_t f = frame.data()[i];
    if (f < 0) throw InputError(fmt::format("defects: row {}: frame {} is negative", i, f));
    if (!std::isfinite(x.data()[i]) || !std::isfinite(y.data()[i]))
      throw InputError(fmt::format("defects: row {}: position ({}, {}) is not finite", i, x.data()[i], y.data()[i]));
    const double q = charge.data()[i];
    if (q != 0.5 && q != -0.5 && q != 1 && q != -1)
      throw InputError(fmt::format("defects: row {}: charge {} (expected +-0.5 or +-1)", i, q));
    last = std::max(last, f);
  }
  int nf = int(last + 1);
  if (n_frames) {
    if (*n_frames < nf)
      throw Error(fmt::format("n_frames {} is below the frames of the detections ({})", *n_frames, nf));
    nf = *n_frames;
  }
  if (times && nf == 0) nf = int(times->size());
  if (nf < 1) throw InputError("defects: no frames (give n_frames or times for an empty table)");
  std::vector<double> t(static_cast<std::size_t>(nf));
  if (times) {
    if (int(times->size()) != nf) throw Error(fmt::format("times: {} values for {} frames", times->size(), nf));
    t = *times;
    for (int k = 1; k < nf; ++k)
      if (!(t[std::size_t(k)] > t[std::size_t(k) - 1]))
        throw Error(
            fmt::format("times must increase: frame {} at {} after {}", k, t[std::size_t(k)], t[std::size_t(k) - 1]));
  } else {
    for (int k = 0; k < nf; ++k) t[std::size_t(k)] = k * frame_interval;
  }
  // The grid only matters on periodic domains (minimum-image displacements).
  io::Grid g;
  g.h = h;
  g.nx = g.ny = 1;
  g.periodic = periodic;
  if (!(std::isfinite(h) && h > 0)) throw Error(fmt::format("h must be a positive number, got {}", h));
  if (periodic) {
    if (!shape || shape->first < 2 || shape->second < 2)
      throw Error("periodic=True needs shape=(rows, columns) of the grid the defects were found on");
    g.ny = shape->first;
    g.nx = shape->second;
  }
  std::vector<std::vector<analysis::Defect>> per_frame(static_cast<std::size_t>(nf));
  for (py::ssize_t i = 0; i < n; ++i) {
    analysis::Defect d;
    d.position = {x.data()[i], y.data()[i]};
    d.charge = charge.data()[i];
    d.axis = axis ? axis->data()[i] : io::kNaN;
    per_frame[std::size_t(frame.data()[i])].push_back(d);
  }
  // The order of find_defects (y, then x; then charge), so that the rows' order
  // does not matter.
  for (auto& v : per_frame)
    std::stable_sort(v.begin(), v.end(), [](const analysis::Defect& a, const analysis::Defect& b) {
      if (a.position[1] != b.position[1]) return a.position[1] < b.position[1];
      if (a.position[0] != b.position[0]) return a.position[0] < b.position[0];
      return a.charge < b.charge;
    });
  analysis::TrackingOptions topt;
  topt.max_displacement = max_displacement;
  topt.memory = memory;
  topt.pair_distance = pair;
  analysis::TrackingTables tt;
  {
    py::gil_scoped_release nogil;
    tt = analysis::tracking_tables(analysis::track_defects(per_frame, t, g, topt), t, persistent_frames);
  }
  tt.summary["n_frames"] = nf;
  tt.summary["max_displacement"] = max_displacement;
  tt.summary["memory"] = memory;
  tt.summary["pair_distance"] = pair;
  py::dict out = tracking_dict(tt);
  out["summary"] = json_to_py(tt.summary);
  return out;
}

// -------------------------------------------------------------- trajectory --

template <class T>
py::array_t<T> array_2d(const std::vector<T>& v, int rows, int cols) {
  py::array_t<T> a({py::ssize_t(rows), py::ssize_t(cols)});
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::dict frame_dict(const io::Frame& f) {
  py::dict d;
  d["index"] = f.index;
  d["time"] = f.time;
  d["step"] = f.step;
  d["nx"] = f.grid.nx;
  d["ny"] = f.grid.ny;
  d["h"] = f.grid.h;
  d["periodic"] = f.grid.periodic;
  d["energy"] = py::cast(f.energy);
  d["solver"] = py::cast(f.solver);
  d["allowed"] = f.allowed.empty() ? py::object(py::none()) : py::object(array_2d(f.allowed, f.grid.ny, f.grid.nx));
  py::list cells;
  for (const auto& c : f.cells) {
    py::dict cd;
    cd["label"] = c.label;
    cd["ox"] = c.patch.ox;
    cd["oy"] = c.patch.oy;
    cd["phi"] = array_2d(c.phi, c.patch.h, c.patch.w);
    cd["com"] = py::make_tuple(c.com[0], c.com[1]);
    cd["velocity"] = py::make_tuple(c.velocity[0], c.velocity[1]);
    cd["polarity"] = py::make_tuple(c.polarity[0], c.polarity[1]);
    cd["orientation"] = c.orientation;
    py::dict fields;
    for (const auto& [name, v] : c.fields) fields[py::str(name)] = array_2d(v, c.patch.h, c.patch.w);
    cd["fields"] = fields;
    cd["scalars"] = py::cast(c.scalars);
    cells.append(cd);
  }
  d["cells"] = cells;
  return d;
}

[[noreturn]] void raise(py::handle type, const Error& e) {
  py::object exc = type(e.what());
  exc.attr("exit_code") = int(e.code());
  PyErr_SetObject(type.ptr(), exc.ptr());
  throw py::error_already_set();
}

}  // namespace

PYBIND11_MODULE(_cellfield, m) {
  m.doc() = "cellfield's analysis library on NumPy arrays (docs/python.md)";

  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<InputError> input_error(m, "InputError", error.ptr());
  static py::exception<RuntimeFailure> runtime_failure(m, "RuntimeFailure", error.ptr());
  error.attr("exit_code") = int(ExitCode::usage);
  input_error.attr("exit_code") = int(ExitCode::input);
  runtime_failure.attr("exit_code") = int(ExitCode::runtime);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const py::error_already_set&) {
      throw;
    } catch (const InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const RuntimeFailure& e) {
      PyErr_SetString(runtime_failure.ptr(), e.what());
    } catch (const Error& e) {
      // Any other exit code: the class Error with that code on the instance.
      if (e.code() == ExitCode::usage)
        PyErr_SetString(error.ptr(), e.what());
      else
        raise(error, e);
    }
  });

  m.def("analyze_cells", &analyze_cells, py::arg("labels"), py::kw_only(), py::arg("pixel_size") = py::str("1"),
        py::arg("frame_interval") = py::str("1"), py::arg("skeleton") = false,
        py::arg("max_pixels") = io::kDefaultMaxImagePixels, py::arg("every") = 1, py::arg("first_frame") = 0,
        py::arg("last_frame") = py::none(), py::arg("max_gap") = py::none(), py::arg("merge_length") = py::none(),
        py::arg("min_contact") = py::none(), py::arg("min_exposed") = py::none(), py::arg("rim_cells") = "auto",
        py::arg("kgamma_variable") = "ar", py::arg("include_border") = false, py::arg("frame") = py::none(),
        py::arg("snapshots") = std::vector<int>{}, py::arg("neighbours") = "auto",
        py::arg("min_interaction") = py::none(), py::arg("reach") = py::none(), py::arg("max_void") = py::none(),
        py::arg("rosette_fractions") = py::none());
  m.def("analyze_defects", &analyze_defects, py::arg("labels"), py::kw_only(), py::arg("pixel_size") = py::str("1"),
        py::arg("frame_interval") = py::str("1"), py::arg("skeleton") = false,
        py::arg("max_pixels") = io::kDefaultMaxImagePixels, py::arg("every") = 1, py::arg("first_frame") = 0,
        py::arg("last_frame") = py::none(), py::arg("coarse_length") = py::none(),
        py::arg("min_coverage") = analysis::kDefaultMinCoverage, py::arg("tensor") = "auto",
        py::arg("method") = "degenerate", py::arg("max_displacement") = py::none(), py::arg("memory") = 3,
        py::arg("pair_distance") = py::none(), py::arg("persistent_frames") = analysis::kDefaultPersistentFrames,
        py::arg("figure_frame") = py::none(), py::arg("orientation") = "cell-shape", py::arg("sigma") = py::none(),
        py::arg("gradient_sigma") = py::none(), py::arg("angle_unit") = py::none(),
        py::arg("angle_direction") = py::none(), py::arg("weight") = py::none(),
        py::arg("min_weight") = analysis::kDefaultMinWeight);

  m.def("analyze_flow", &analyze_flow, py::arg("data"), py::kw_only(), py::arg("pixel_size") = py::str("1"),
        py::arg("frame_interval") = py::str("1"), py::arg("skeleton") = false,
        py::arg("max_pixels") = io::kDefaultMaxImagePixels, py::arg("every") = 1, py::arg("first_frame") = 0,
        py::arg("last_frame") = py::none(), py::arg("spacing") = py::none(), py::arg("dr") = py::none(),
        py::arg("strain_box") = 8.0, py::arg("strain_points") = 16, py::arg("coarse_length") = py::none());
  m.def("analyze_confinement", &analyze_confinement, py::arg("data"), py::kw_only(),
        py::arg("pixel_size") = py::str("1"), py::arg("frame_interval") = py::str("1"), py::arg("skeleton") = false,
        py::arg("max_pixels") = io::kDefaultMaxImagePixels, py::arg("every") = 1, py::arg("first_frame") = 0,
        py::arg("last_frame") = py::none(), py::arg("center") = py::none(), py::arg("dr") = py::none(),
        py::arg("spacing") = py::none());

  m.def("find_defects", &find_defects, py::arg("s11"), py::arg("s12"), py::kw_only(), py::arg("h") = 1.0,
        py::arg("periodic") = false, py::arg("method") = "degenerate", py::arg("probe_radius") = py::none(),
        py::arg("valid") = py::none());

  m.def("track_defects", &track_defects, py::arg("frame"), py::arg("x"), py::arg("y"), py::arg("charge"), py::kw_only(),
        py::arg("axis") = py::none(), py::arg("times") = py::none(), py::arg("frame_interval") = 1.0,
        py::arg("periodic") = false, py::arg("shape") = py::none(), py::arg("h") = 1.0, py::arg("max_displacement"),
        py::arg("memory") = 3, py::arg("pair_distance") = py::none(), py::arg("n_frames") = py::none(),
        py::arg("persistent_frames") = analysis::kDefaultPersistentFrames);

  py::class_<io::TrajectoryReader>(m, "Trajectory")
      .def(py::init([](const py::object& path) {
             return std::make_unique<io::TrajectoryReader>(
                 py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>());
           }),
           py::arg("path"))
      .def_property_readonly("n_frames", &io::TrajectoryReader::n_frames)
      .def("__len__", &io::TrajectoryReader::n_frames)
      .def(
          "read",
          [](const io::TrajectoryReader& r, int k) {
            if (k < 0) k += r.n_frames();
            if (k < 0 || k >= r.n_frames())
              throw py::index_error(fmt::format("frame {} is beyond the {} frames of the trajectory", k, r.n_frames()));
            io::Frame f;
            {
              py::gil_scoped_release nogil;
              f = r.read(k);
            }
            return frame_dict(f);
          },
          py::arg("k"))
      .def_property_readonly("description", &io::TrajectoryReader::description)
      .def_property_readonly("params_toml", &io::TrajectoryReader::params_toml)
      .def_property_readonly("format_version", &io::TrajectoryReader::format_version)
      .def_property_readonly("layout", [](const io::TrajectoryReader& r) {
        const auto& l = r.layout();
        py::dict d;
        d["nx"] = l.grid.nx;
        d["ny"] = l.grid.ny;
        d["h"] = l.grid.h;
        d["periodic"] = l.grid.periodic;
        d["n_cells"] = l.n_cells;
        d["patch_size"] = l.patch_size;
        d["model"] = l.model;
        d["energy_terms"] = l.energy_terms;
        d["solver_stats"] = l.solver_stats;
        d["cell_fields"] = l.cell_fields;
        d["cell_scalars"] = l.cell_scalars;
        d["level_sets"] = l.level_sets == io::LevelSetStorage::compact ? "compact" : "full";
        return d;
      });
}

}  // namespace cellfield::python
