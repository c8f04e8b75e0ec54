// `cellfield analyze flow`: velocity field from the cell velocities, vorticity
// correlation C_w(r) and its first minimum, strain rate around +1/2 defects
// (docs/defects-and-flow.md).
#include <fmt/format.h>
#include <hdf5.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cellfield/analysis/defect_flow.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/table.hpp"
#include "cli_checks.hpp"
#include "input_options.hpp"
#include "plot.hpp"
#include "subcommands.hpp"

namespace cellfield::apps {


namespace {

struct FlowCliOptions {
  input::InputOptions in;
  double spacing = io::kNaN;
  double dr = io::kNaN;
  double box = 8;
  int n = 16;
  double coarse_length = io::kNaN;
};

// strain.h5: /E_xy, /E_yy, /E_xx (n x n, row = eta, column = xi), /coord (n),
// attributes n_defects, box. Written to `tmp` (the output batch's temporary
// name); a failed write names `path` and the system's reason.
void write_strain_h5(const analysis::StrainMap& m, const std::string& tmp, const std::string& path) {
  H5E_auto2_t old_func = nullptr;
  void* old_data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &old_func, &old_data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // cellfield reports its own message
  bool ok = true;
  int err = 0;
  auto check = [&](long long st) {
    if (st < 0 && ok) ok = false, err = errno;
    return st;
  };
  const hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  check(f);
  auto dataset = [&](const char* name, const std::vector<double>& v, int rank) {
    hsize_t dims[2] = {hsize_t(m.n), hsize_t(m.n)};
    const hid_t sp = H5Screate_simple(rank, dims, nullptr);
    const hid_t d = check(H5Dcreate2(f, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()));
    check(H5Dclose(d));
    H5Sclose(sp);
  };
  auto attr = [&](const char* name, hid_t type, const void* v) {
    const hid_t sp = H5Screate(H5S_SCALAR);
    const hid_t a = check(H5Acreate2(f, name, type, sp, H5P_DEFAULT, H5P_DEFAULT));
    check(H5Awrite(a, type, v));
    check(H5Aclose(a));
    H5Sclose(sp);
  };
  if (ok) {
    dataset("E_xy", m.exy, 2);
    dataset("E_yy", m.eyy, 2);
    dataset("E_xx", m.exx, 2);
    dataset("coord", m.coord, 1);
    const long long nd = m.n_defects;
    attr("n_defects", H5T_NATIVE_LLONG, &nd);
    attr("box", H5T_NATIVE_DOUBLE, &m.box);
    check(H5Fflush(f, H5F_SCOPE_GLOBAL));
    check(H5Fclose(f));
  }
  H5Eset_auto2(H5E_DEFAULT, old_func, old_data);
  if (!ok) {
    std::remove(tmp.c_str());
    throw Error(fmt::format("{}: cannot write: {}", path, err ? std::strerror(err) : "HDF5 write failed"),
                ExitCode::runtime);
  }
}

void run(const FlowCliOptions& o) {
  const auto source = input::open_input(o.in);
  analysis::FlowAnalysisOptions opts;
  opts.spacing = o.spacing;
  opts.correlation_dr = o.dr;
  opts.strain_box = o.box;
  opts.strain_n = o.n;
  opts.nematic.coarse_length = o.coarse_length;
  analysis::FlowAnalysisResult res = analysis::analyze_flow(*source, opts);

  const auto dir = input::output_dir(o.in.out);
  io::OutputBatch batch;  // every table or none (docs/errors.md)
  io::write_csv(res.correlation, (dir / "vorticity_correlation.csv").string());
  io::write_csv(res.frames, (dir / "flow_frames.csv").string());
  const auto& m = res.strain;
  const io::Table map = analysis::strain_map_table(m);
  io::write_csv(map, (dir / "strain_map.csv").string());
  write_strain_h5(m, batch.stage((dir / "strain.h5").string()), (dir / "strain.h5").string());
  res.summary["units"] = input::units_json(o.in, source->is_simulation());
  io::write_json(res.summary, (dir / "summary.json").string());
  batch.commit();
  const auto& s = res.summary;
  if (!o.in.quiet)
    std::cout << fmt::format(
      "{}: {} frames with velocities, first minimum of C_w at r = {}, {} +1/2 defects in the "
      "strain average\n",
      source->description(), s["n_frames_used"].dump(), s["vorticity_min_r"].dump(),
      s["n_defects_in_strain_average"].dump());
  std::cout.flush();
  if (!o.in.no_figures) run_plot_script("flow", o.in.out, "the tables are complete", o.in.quiet);
}

}  // namespace

void register_analyze_flow(CLI::App& analyze) {
  auto o = std::make_shared<FlowCliOptions>();
  CLI::App* cmd = analyze.add_subcommand(
      "flow",
      "Velocity field, vorticity correlation C_w(r) and strain rate around +1/2 defects "
      "(see docs/defects-and-flow.md)");
  input::add_input_options(cmd, o->in);
  cmd->add_option("--spacing", o->spacing,
                  "spacing of the velocity grid, length units, rounded to a multiple of the "
                  "grid spacing (default: a quarter of the mean cell radius)")
      ->check(cli::positive);
  cmd->add_option("--dr", o->dr, "radial step of C_w(r), length units (default: --spacing)")
      ->check(cli::positive);
  cmd->add_option("--strain-box", o->box, "side of the box around each +1/2, length units")
      ->check(cli::positive)
      ->capture_default_str();
  cmd->add_option("--strain-points", o->n, "points per side of the strain maps")
      ->check(CLI::Range(2, 512))
      ->capture_default_str();
  cmd->add_option("--coarse-length", o->coarse_length,
                  "coarse-graining of the nematic field for the defects, length units "
                  "(default: mean cell radius)")
      ->check(cli::non_negative);
  cmd->callback([o]() { run(*o); });
}

}  // namespace cellfield::apps
