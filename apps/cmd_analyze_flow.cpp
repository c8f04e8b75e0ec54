// `cellfield analyze flow`: velocity field from the cell velocities, vorticity
// correlation C_w(r) and its first minimum, strain rate around +1/2 defects
// (docs/defects-and-flow.md).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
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
  io::write_hdf5_arrays(analysis::strain_map_hdf5(m), (dir / "strain.h5").string());
  res.summary["units"] = input::units_json(o.in, source->is_simulation());
  res.summary["frames_selected"] = input::selection_json(o.in);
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
  CLI::App* cmd =
      analyze.add_subcommand("flow",
                             "Velocity field, vorticity correlation C_w(r) and strain rate around +1/2 defects "
                             "(see docs/defects-and-flow.md)");
  input::add_input_options(cmd, o->in);
  cmd->add_option("--spacing", o->spacing,
                  "spacing of the velocity grid, length units, rounded to a multiple of the "
                  "grid spacing (default: a quarter of the mean cell radius)")
      ->check(cli::positive);
  cmd->add_option("--dr", o->dr, "radial step of C_w(r), length units (default: --spacing)")->check(cli::positive);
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
