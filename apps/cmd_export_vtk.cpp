// `cellfield export-vtk INPUT --out DIR`: a trajectory or label images as a
// ParaView time series (docs/vtk.md). Per frame: image data on the frame's grid
// (sum of the phase fields, label map, nematic field, velocity field) and poly
// data (cell contours with per-cell attributes, cell centres with velocity
// vectors, +-1/2 defects with charge and axis); DIR/cellfield.pvd opens all of
// it in ParaView in one step.
//
// The cell quantities are those of `analyze cells` (analyze_frame), the nematic
// field and defects those of `analyze defects` with its defaults, the velocity
// field that of `analyze flow` (interpolated on the frame's own grid here).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cellfield/io/error.hpp"
#include "cli_checks.hpp"
#include "input_options.hpp"
#include "sweep.hpp"
#include "subcommands.hpp"

#ifdef CELLFIELD_WITH_VTK
#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/analysis/defects.hpp"
#include "cellfield/analysis/nematic_field.hpp"
#include "cellfield/analysis/tracks.hpp"
#include "cellfield/analysis/velocity_field.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/vtk.hpp"
#endif

namespace cellfield::apps {

namespace {

namespace fs = std::filesystem;

struct ExportOptions {
  input::InputOptions in;
  int every = 1;
  int max_frames = -1;
  double coarse_length = io::kNaN;
  bool no_nematic = false;
  bool no_velocity = false;
  bool no_defects = false;
  std::string precision = "float";
};

#ifdef CELLFIELD_WITH_VTK

using analysis::Vec2;
using io::vtk::Array;

Array array(const std::string& name, int components = 1) { return Array{name, components, {}}; }

void push3(Array& a, double x, double y) {
  a.values.push_back(x);
  a.values.push_back(y);
  a.values.push_back(0.0);
}

// Per-cell numbers of one frame, shared by the contour and the centre files.
struct CellData {
  std::vector<int> track;
  std::vector<Vec2> velocity;
  std::vector<int> q;
};

// The per-cell attributes, one tuple per entry of `cells` (cell indices).
std::vector<Array> cell_arrays(const io::Frame& f, const analysis::FrameAnalysis& fa, const CellData& cd,
                               const std::vector<int>& cells) {
  std::vector<Array> out = {array("label"),       array("track"),        array("q"),           array("area"),
                            array("perimeter"),   array("aspect_ratio"), array("orientation"), array("S11"),
                            array("S12"),         array("psi6"),         array("on_border"),   array("speed"),
                            array("velocity", 3), array("long_axis", 3), array("polarity", 3)};
  for (int i : cells) {
    const auto& g = fa.shapes[std::size_t(i)].geometry;
    const Vec2& v = cd.velocity[std::size_t(i)];
    const auto& p = f.cells[std::size_t(i)].polarity;
    const double vals[] = {double(f.cells[std::size_t(i)].label),
                           double(cd.track[std::size_t(i)]),
                           double(cd.q[std::size_t(i)]),
                           g.area,
                           g.perimeter,
                           g.aspect_ratio,
                           g.orientation,
                           g.shape[0],
                           g.shape[1],
                           fa.psi6[std::size_t(i)],
                           g.on_border ? 1.0 : 0.0,
                           std::hypot(v[0], v[1])};
    for (std::size_t k = 0; k < std::size(vals); ++k) out[k].values.push_back(vals[k]);
    push3(out[12], v[0], v[1]);
    push3(out[13], std::cos(g.orientation), std::sin(g.orientation));
    push3(out[14], p[0], p[1]);
  }
  return out;
}

struct Written {
  std::string fields, cells, centres, defects;  // relative to DIR
};

Written export_frame(const io::Frame& f, bool is_image, const ExportOptions& o, analysis::CellTracker& tracker,
                     const fs::path& dir, int k) {
  analysis::CellAnalysisOptions copt;
  copt.contour_frame = -1;
  const analysis::FrameAnalysis fa = analysis::analyze_frame(f, copt);
  const std::size_t n = f.cells.size();
  const analysis::CellTracker::Step st = tracker.add(f, fa.shapes);
  CellData cd;
  cd.track = st.track;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& v = f.cells[i].velocity;  // the producer's where known (as analyze flow)
    cd.velocity.push_back(std::isfinite(v[0]) && std::isfinite(v[1]) ? Vec2{v[0], v[1]} : st.velocity[i]);
    cd.q.push_back(int(fa.topology.neighbours[i].size()));
  }
  Written w;
  const auto precision = o.precision == "double" ? io::vtk::Precision::float64 : io::vtk::Precision::float32;
  const std::string stem = fmt::format("{:05d}", k);

  // Image data on the frame's grid.
  io::vtk::ImageData img;
  img.grid = f.grid;
  {
    Array sum = array("phi_sum"), label = array("label");
    io::PhaseMaps maps = io::phase_maps(f);
    sum.values = std::move(maps.phi_sum);
    label.values.assign(maps.label.begin(), maps.label.end());
    img.point_data.push_back(std::move(sum));
    img.point_data.push_back(std::move(label));
  }
  if (!f.allowed.empty()) {
    Array a = array("allowed");
    a.values.assign(f.allowed.begin(), f.allowed.end());
    img.point_data.push_back(std::move(a));
  }
  std::vector<analysis::Defect> defects;
  if (!o.no_nematic || !o.no_defects) {
    analysis::NematicOptions nopt;
    nopt.coarse_length = o.coarse_length;
    const analysis::NematicField nf = analysis::nematic_field(f, fa.shapes, nopt, is_image);
    if (!o.no_nematic) {
      Array s11 = array("S11"), s12 = array("S12"), order = array("order"), dir3 = array("director", 3),
            cov = array("coverage"), valid = array("valid");
      s11.values = nf.s11;
      s12.values = nf.s12;
      cov.values = nf.coverage;
      valid.values.assign(nf.valid.begin(), nf.valid.end());
      for (int iy = 0; iy < f.grid.ny; ++iy)
        for (int ix = 0; ix < f.grid.nx; ++ix) {
          const std::size_t kk = std::size_t(iy) * f.grid.nx + ix;
          const double th = nf.director(ix, iy);
          order.values.push_back(std::hypot(nf.s11[kk], nf.s12[kk]));
          push3(dir3, std::cos(th), std::sin(th));
        }
      for (Array* a : {&s11, &s12, &order, &dir3, &cov, &valid}) img.point_data.push_back(std::move(*a));
    }
    if (!o.no_defects) defects = analysis::find_defects(nf, analysis::DefectMethod::degenerate);
  }
  if (!o.no_velocity) {
    std::vector<Vec2> centres;
    for (const auto& s : fa.shapes) centres.push_back(s.geometry.com);
    analysis::VectorField vf;
    vf.grid = f.grid;
    if (n > 0) {
      vf = analysis::interpolate_velocity(f.grid, f.grid, centres, cd.velocity, f.allowed);
    }
    vf.vx.resize(std::size_t(f.grid.size()), io::kNaN);
    vf.vy.resize(std::size_t(f.grid.size()), io::kNaN);
    const std::vector<double> om = analysis::vorticity(vf);
    Array vel = array("velocity", 3), speed = array("speed"), vort = array("vorticity");
    for (std::size_t kk = 0; kk < vf.vx.size(); ++kk) {
      push3(vel, vf.vx[kk], vf.vy[kk]);
      speed.values.push_back(std::hypot(vf.vx[kk], vf.vy[kk]));
    }
    vort.values = om;
    vort.values.resize(vf.vx.size(), io::kNaN);
    img.point_data.push_back(std::move(vel));
    img.point_data.push_back(std::move(speed));
    img.point_data.push_back(std::move(vort));
  }
  w.fields = "frames/fields_" + stem + ".vti";
  io::vtk::write_image_data(img, (dir / w.fields).string(), precision);

  // Cell contours: one polygon per closed phi = 0 loop, moved with the cell so
  // that its centre of mass lies in the box.
  io::vtk::PolyData cells;
  std::vector<int> owner;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& s = fa.shapes[i];
    const double dx = s.geometry.com[0] - s.geometry.com_unwrapped[0];
    const double dy = s.geometry.com[1] - s.geometry.com_unwrapped[1];
    for (const analysis::Contour& c : s.contours) {
      if (c.size() < 3) continue;
      std::vector<long> loop;
      for (const Vec2& p : c) {
        loop.push_back(long(cells.points.size()));
        cells.points.push_back({p[0] + dx, p[1] + dy});
      }
      cells.polygons.push_back(std::move(loop));
      owner.push_back(int(i));
    }
  }
  cells.cell_data = cell_arrays(f, fa, cd, owner);
  w.cells = "frames/cells_" + stem + ".vtp";
  io::vtk::write_poly_data(cells, (dir / w.cells).string(), precision);

  // Cell centres with velocity vectors (Glyph by "velocity").
  io::vtk::PolyData centres;
  std::vector<int> all;
  for (std::size_t i = 0; i < n; ++i) {
    centres.vertices.push_back(long(i));
    centres.points.push_back(fa.shapes[i].geometry.com);
    all.push_back(int(i));
  }
  centres.point_data = cell_arrays(f, fa, cd, all);
  w.centres = "frames/centres_" + stem + ".vtp";
  io::vtk::write_poly_data(centres, (dir / w.centres).string(), precision);

  if (!o.no_defects) {
    io::vtk::PolyData dp;
    Array charge = array("charge"), axis = array("axis"), axis3 = array("axis_vector", 3);
    for (const analysis::Defect& d : defects) {
      dp.vertices.push_back(long(dp.points.size()));
      dp.points.push_back(d.position);
      charge.values.push_back(d.charge);
      axis.values.push_back(d.axis);
      push3(axis3, std::cos(d.axis), std::sin(d.axis));
    }
    dp.point_data = {std::move(charge), std::move(axis), std::move(axis3)};
    w.defects = "frames/defects_" + stem + ".vtp";
    io::vtk::write_poly_data(dp, (dir / w.defects).string(), precision);
  }
  return w;
}

void run(const ExportOptions& o) {
  const auto source = input::open_input(o.in);
  if (source->n_frames() < 1) throw InputError("no frames in " + source->description());

  const fs::path dir = input::output_dir(o.in.out, "frames");

  analysis::CellTracker tracker(source->is_simulation());
  std::vector<io::vtk::CollectionEntry> all, fields, cells, centres, defects;
  int written = 0;
  for (int k = 0; k < source->n_frames(); k += o.every) {
    if (o.max_frames >= 0 && written >= o.max_frames) break;
    const io::Frame f = source->read(k);
    const Written w = export_frame(f, !source->is_simulation(), o, tracker, dir, k);
    ++written;
    const double t = f.time;
    all.push_back({t, 0, "fields", w.fields});
    all.push_back({t, 1, "cells", w.cells});
    all.push_back({t, 2, "centres", w.centres});
    fields.push_back({t, 0, "fields", w.fields});
    cells.push_back({t, 0, "cells", w.cells});
    centres.push_back({t, 0, "centres", w.centres});
    if (!w.defects.empty()) {
      all.push_back({t, 3, "defects", w.defects});
      defects.push_back({t, 0, "defects", w.defects});
    }
    // Rewritten after every frame: a long export can be watched as it grows.
    io::vtk::write_collection(all, (dir / "cellfield.pvd").string());
  }
  io::vtk::write_collection(fields, (dir / "fields.pvd").string());
  io::vtk::write_collection(cells, (dir / "cells.pvd").string());
  io::vtk::write_collection(centres, (dir / "centres.pvd").string());
  if (!defects.empty()) io::vtk::write_collection(defects, (dir / "defects.pvd").string());
  std::cout << fmt::format("{}: {} frames exported to {}\n", source->description(), written,
                           (dir / "cellfield.pvd").string());
}

#else

void run(const ExportOptions&) {
  throw Error(
      "export-vtk: this cellfield was built without VTK 9 (install libvtk9-dev and "
      "reconfigure)");
}

#endif

}  // namespace

// Called from main.cpp under CELLFIELD_HAVE_EXPORT_VTK. The sweep subcommand
// is registered from here too, since main.cpp has no registration point of its
// own for it (both are defined in cmake/vtk_export.cmake).
void register_export_vtk(CLI::App& app) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* cmd =
      app.add_subcommand("export-vtk",
                         "Export a trajectory or label images as a ParaView time series (.pvd of .vti/.vtp; "
                         "see docs/vtk.md)");
  input::add_input_options(cmd, o->in, false);
  cmd->add_option("--every", o->every, "export every N-th frame")->check(cli::positive)->capture_default_str();
  cmd->add_option("--max-frames", o->max_frames, "export at most this many frames")->check(cli::non_negative);
  cmd->add_option("--coarse-length", o->coarse_length,
                  "Gaussian coarse-graining of the nematic field, length units (default: the "
                  "mean cell radius; 0 = none)")
      ->check(cli::non_negative);
  cmd->add_flag("--no-nematic", o->no_nematic, "leave the nematic field out of the .vti files");
  cmd->add_flag("--no-velocity", o->no_velocity, "leave the velocity field out of the .vti files");
  cmd->add_flag("--no-defects", o->no_defects, "write no defect files");
  cmd->add_option("--precision", o->precision,
                  "float: arrays as float32 (half the size); double: float64 (both zlib-compressed)")
      ->check(CLI::IsMember({"float", "double"}))
      ->capture_default_str();
  cmd->callback([o]() { run(*o); });
  register_sweep(app);
}

}  // namespace cellfield::apps
