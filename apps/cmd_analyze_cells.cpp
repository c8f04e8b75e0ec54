// `cellfield analyze cells`: per-cell shapes, neighbours, vertices, rosettes,
// coordination and shape statistics of a trajectory or of segmented images.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/table.hpp"
#include "cli_checks.hpp"
#include "input_options.hpp"
#include "plot.hpp"

namespace cellfield::apps {

namespace {

struct AnalyzeCellsOptions {
  input::InputOptions in;
  std::string neighbours = "auto";
  double min_interaction = io::kNaN;
  double max_gap = io::kNaN;
  double reach = io::kNaN;
  double max_void = io::kNaN;
  double merge_length = io::kNaN;
  double min_contact = io::kNaN;
  double min_exposed = io::kNaN;
  std::string rim = "auto";
  std::string kgamma = "ar";
  bool include_border = false;
  int frame = analysis::kLastFrame;
  std::vector<int> snapshots;
  std::vector<double> rosette_fractions = analysis::CellAnalysisOptions{}.rosette_radius_fractions;
};

void run(const AnalyzeCellsOptions& o) {
  const auto source = input::open_input(o.in);

  analysis::CellAnalysisOptions opts;
  opts.topology.relation = analysis::parse_neighbour_relation(o.neighbours);
  opts.topology.min_interaction = o.min_interaction;
  opts.topology.max_gap = o.max_gap;
  opts.topology.reach = o.reach;
  opts.topology.max_void = o.max_void;
  opts.topology.merge_length = o.merge_length;
  opts.topology.min_contact = o.min_contact;
  opts.topology.min_exposed = o.min_exposed;
  opts.rim = analysis::parse_rim_cells(o.rim);
  opts.include_border = o.include_border;
  if (o.frame != analysis::kLastFrame && o.frame >= source->n_frames())
    throw Error(fmt::format("--frame {} is beyond the {} frames of '{}'", o.frame, source->n_frames(), o.in.input));
  opts.contour_frame = o.frame;
  for (int k : o.snapshots)
    if (k >= source->n_frames())
      throw Error(
          fmt::format("--snapshots: frame {} is beyond the {} frames of '{}'", k, source->n_frames(), o.in.input));
  opts.snapshot_frames = o.snapshots;
  opts.kgamma = analysis::parse_kgamma_variable(o.kgamma);
  opts.rosette_radius_fractions = o.rosette_fractions;

  analysis::CellAnalysisResult res = analysis::analyze_cells(*source, opts);

  const std::filesystem::path dir = input::output_dir(o.in.out);
  io::OutputBatch batch;  // every table or none (docs/errors.md)
  io::write_csv(res.cells, (dir / "cells.csv").string());
  io::write_csv(res.vertices, (dir / "vertices.csv").string());
  io::write_csv(res.msd, (dir / "msd.csv").string());
  io::write_csv(res.tracks, (dir / "tracks.csv").string());
  io::write_csv(res.contours, (dir / "contours.csv").string());
  io::write_csv(res.frames, (dir / "frames.csv").string());
  res.summary["units"] = input::units_json(o.in, source->is_simulation());
  res.summary["frames_selected"] = input::selection_json(o.in);
  // Where the phase fields of a simulation are (the phase-field figure reads them).
  if (source->is_simulation() && io::is_cellfield_trajectory(o.in.input))
    res.summary["trajectory"] = {{"path", std::filesystem::absolute(o.in.input).string()},
                                 {"every", std::max(1, o.in.every)},
                                 {"first", o.in.first_frame}};
  else
    res.summary["trajectory"] = nullptr;
  io::write_json(res.summary, (dir / "summary.json").string());
  batch.commit();

  const auto& s = res.summary;
  if (!o.in.quiet)
    std::cout << fmt::format("{}: {} frames, {} cells ({} used), mean q {}, mu {}, {} vertices, {} rosettes\n",
                             source->description(), s["n_frames"].dump(), s["n_cells"].dump(), s["n_cells_used"].dump(),
                             s["mean_q"].dump(), s["mu"].dump(), s["n_vertices"].dump(), s["n_rosettes"].dump());
  std::cout.flush();
  if (!o.in.no_figures) run_plot_script("cells", o.in.out, "the tables are complete", o.in.quiet);
}

}  // namespace

void register_analyze_cells(CLI::App& analyze) {
  auto o = std::make_shared<AnalyzeCellsOptions>();
  CLI::App* cmd =
      analyze.add_subcommand("cells",
                             "Cell shapes, neighbours, vertices, rosettes, P(q) and k-Gamma of a trajectory "
                             "or of label images (see docs/analysis.md)");
  input::add_input_options(cmd, o->in);
  cmd->add_option("--neighbours", o->neighbours,
                  "neighbour relation: tiling = the tiling the phase fields define (each point to the "
                  "cell with the largest phi within --reach of its boundary; needs a trajectory), "
                  "interaction = the cells' interaction integral (needs a trajectory), membrane = a "
                  "shared membrane within --max-gap; auto = tiling for trajectories unless --max-gap "
                  "or --min-contact is given, membrane for images")
      ->check(CLI::IsMember({"auto", "interaction", "membrane", "tiling"}))
      ->capture_default_str();
  cmd->add_option("--reach", o->reach,
                  "tiling relation: how far outside its zero level set a cell's region reaches, length "
                  "units (default: the interaction range of --min-interaction, 3.31 eps at 0.01)")
      ->check(cli::non_negative);
  cmd->add_option("--max-void", o->max_void,
                  "tiling relation: largest background region enclosed by cells that is a junction void and "
                  "is shared out to the cells around it, length units^2 (default: 0.25 of the frame's mean "
                  "cell area; 0 keeps every void)")
      ->check(cli::non_negative);
  cmd->add_option("--min-interaction", o->min_interaction,
                  "interaction relation: fraction of a flat touching contact's interaction along "
                  "one side of a regular hexagon of the pair's mean area that makes two cells "
                  "neighbours (default 0.01); tiling relation: sets the default --reach")
      ->check(cli::open_fraction);
  cmd->add_option("--max-gap", o->max_gap,
                  "widest gap between two cells that still counts as a shared membrane, length "
                  "units (default: 2 pixels / grid spacings; interaction relation: the "
                  "interaction range)")
      ->check(cli::non_negative);
  cmd->add_option("--merge-length", o->merge_length,
                  "junctions closer than this are one vertex, length units (default: "
                  "max(1.5, (max_gap/h + 1)/2) grid spacings)")
      ->check(cli::positive);
  cmd->add_option("--rosette-fractions", o->rosette_fractions,
                  "merge lengths, as fractions of each frame's mean cell radius sqrt(<A>/pi), at which the "
                  "rosette ratio is measured as well (summary.json rosette_ratio_by_merge_length; "
                  "comma-separated; default 0.05,0.1,0.2,0.4)")
      ->delimiter(',')
      ->check(cli::positive);
  cmd->add_option("--min-contact", o->min_contact,
                  "shortest membrane that makes two cells neighbours, length units (default: "
                  "1.5 grid spacings; shorter contacts are corner contacts)")
      ->check(cli::non_negative);
  cmd->add_option("--frame", o->frame, "frame of the cell map figure and of contours.csv (default: the last)")
      ->check(cli::non_negative);
  cmd->add_option("--snapshots", o->snapshots,
                  "frames (comma-separated) of which a snapshot figure cellmap_frameN.png is "
                  "made as well")
      ->delimiter(',')
      ->check(cli::non_negative);
  cmd->add_option("--kgamma-variable", o->kgamma,
                  "k-Gamma variable: ar = AR/<AR> (the paper), atia = (AR-1)/(<AR>-1), eigen = AR^2/<AR^2> (AR "
                  "read as the ratio of the second-moment tensor's eigenvalues), shape = s/<s> (s the positive "
                  "eigenvalue of the shape tensor S_i); summary.json has every variable's fit in "
                  "k_gamma_by_variable")
      ->check(CLI::IsMember({"ar", "atia", "eigen", "shape"}))
      ->capture_default_str();
  cmd->add_option("--rim-cells", o->rim,
                  "flag cells facing unlabelled background (a stretch of boundary of at least "
                  "--min-exposed with no cell within --max-gap) as on_border: auto = for label "
                  "images and confinements, not for unconfined simulations")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  cmd->add_option("--min-exposed", o->min_exposed,
                  "shortest stretch of boundary facing background that makes a rim cell, length "
                  "units (default: max_gap + 2 pixels / grid spacings)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--include-border", o->include_border,
                "count cells touching the image border, a wall or the background in the "
                "statistics");
  cmd->callback([o]() { run(*o); });
}

}  // namespace cellfield::apps
