// `cellfield analyze defects`: nematic field, +-1/2 defects, their tracks,
// creation / annihilation events and statistics (docs/defects-and-flow.md).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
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

struct DefectCliOptions {
  input::InputOptions in;
  double coarse_length = io::kNaN;
  double min_coverage = analysis::kDefaultMinCoverage;
  std::string tensor = "auto";
  std::string method = "degenerate";
  double max_displacement = io::kNaN;
  int memory = 3;
  double pair_distance = io::kNaN;
  int figure_frame = analysis::kLastFrame;
};

void run(const DefectCliOptions& o) {
  const auto source = input::open_input(o.in);
  analysis::DefectAnalysisOptions opts;
  opts.nematic.coarse_length = o.coarse_length;
  opts.nematic.min_coverage = o.min_coverage;
  opts.nematic.tensor = analysis::parse_cell_tensor(o.tensor);
  opts.method = o.method == "winding" ? analysis::DefectMethod::winding
                                      : analysis::DefectMethod::degenerate;
  opts.max_displacement = o.max_displacement;
  opts.memory = o.memory;
  opts.pair_distance = o.pair_distance;
  if (o.figure_frame != analysis::kLastFrame && o.figure_frame >= source->n_frames())
    throw Error(fmt::format("--figure-frame {} is beyond the {} frames of '{}'", o.figure_frame,
                            source->n_frames(), o.in.input));
  opts.figure_frame = o.figure_frame;
  analysis::DefectAnalysisResult res = analysis::analyze_defects(*source, opts);

  const auto dir = input::output_dir(o.in.out);
  io::OutputBatch batch;  // every table or none (docs/errors.md)
  io::write_csv(res.defects, (dir / "defects.csv").string());
  io::write_csv(res.tracks, (dir / "tracks.csv").string());
  io::write_csv(res.steps, (dir / "defect_steps.csv").string());
  io::write_csv(res.events, (dir / "defect_events.csv").string());
  io::write_csv(res.director, (dir / "director.csv").string());
  io::write_csv(res.contours, (dir / "contours.csv").string());
  res.summary["units"] = input::units_json(o.in, source->is_simulation());
  io::write_json(res.summary, (dir / "summary.json").string());
  for (const std::string& w : res.warnings) std::cerr << "cellfield: warning: " << w << "\n";
  batch.commit();
  const auto& s = res.summary;
  if (!o.in.quiet)
    std::cout << fmt::format(
      "{}: {} frames, {} +1/2 and {} -1/2 detections, {} tracks, {} creations, {} "
      "annihilations, mean +1/2 speed {}\n",
      source->description(), s["n_frames"].dump(), s["n_plus"].dump(), s["n_minus"].dump(),
      s["n_tracks"].dump(), s["n_creations"].dump(), s["n_annihilations"].dump(),
      s["mean_speed_plus"].dump());
  std::cout.flush();
  if (!o.in.no_figures) run_plot_script("defects", o.in.out, "the tables are complete", o.in.quiet);
}

}  // namespace

void register_analyze_defects(CLI::App& analyze) {
  auto o = std::make_shared<DefectCliOptions>();
  CLI::App* cmd = analyze.add_subcommand(
      "defects",
      "Nematic field of the cell shapes, +-1/2 defects, their tracks, creation and annihilation "
      "(see docs/defects-and-flow.md)");
  input::add_input_options(cmd, o->in);
  cmd->add_option("--coarse-length", o->coarse_length,
                  "standard deviation of the Gaussian coarse-graining of the nematic field, "
                  "length units (default: the mean cell radius sqrt(<A>/pi); 0 = none, "
                  "simulations only)")
      ->check(cli::non_negative);
  cmd->add_option("--min-coverage", o->min_coverage,
                  "smallest coarse-grained cell coverage (fraction of the image near a point "
                  "covered by cells) where defects are searched")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--tensor", o->tensor,
                  "per-cell tensor: shape (phase-field gradients, docs/models.md), moment (second "
                  "moments, traceless, normalised), auto (shape for simulations, moment for "
                  "images)")
      ->check(CLI::IsMember({"auto", "shape", "moment"}))
      ->capture_default_str();
  cmd->add_option("--method", o->method,
                  "reported detector: degenerate (zeros of S, charge from sign of delta) or "
                  "winding (director winding around plaquettes); the other cross-checks")
      ->check(CLI::IsMember({"degenerate", "winding"}))
      ->capture_default_str();
  cmd->add_option("--max-displacement", o->max_displacement,
                  "longest link of a defect track, length units (default: mean cell radius)")
      ->check(cli::positive);
  cmd->add_option("--memory", o->memory,
                  "frames a defect may go undetected and keep its track")
      ->check(cli::non_negative)
      ->capture_default_str();
  cmd->add_option("--pair-distance", o->pair_distance,
                  "largest +1/2 to -1/2 distance of a creation or annihilation pair, length "
                  "units (default: twice the mean cell radius)")
      ->check(cli::positive);
  cmd->add_option("--figure-frame,--frame", o->figure_frame,
                  "frame of the director-field figure (default: the last)")
      ->check(cli::non_negative);
  cmd->callback([o, cmd]() {
    // NaN means "the default" inside; given on the command line it is refused.
    if (cmd->count("--coarse-length") > 0 && std::isnan(o->coarse_length))
      throw Error("--coarse-length must be a finite number, got nan");
    run(*o);
  });
}

}  // namespace cellfield::apps
