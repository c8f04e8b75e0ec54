// `cellfield analyze defects`: nematic field, +-1/2 defects, their tracks,
// creation / annihilation events and statistics (docs/defects-and-flow.md);
// the nematic field from cell shapes or from the image itself
// (docs/image-orientation.md).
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
#include "cellfield/io/grey_source.hpp"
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
  int persistent_frames = analysis::kDefaultPersistentFrames;
  int figure_frame = analysis::kLastFrame;
  // Director fields from the image itself (docs/image-orientation.md).
  std::string orientation = "cell-shape";
  double sigma = io::kNaN;
  double gradient_sigma = io::kNaN;
  std::string angle_unit, angle_direction, weight;
  double min_weight = analysis::kDefaultMinWeight;
};

// Options that belong to one orientation source only are refused with the other.
void check_orientation_options(const DefectCliOptions& o, const CLI::App& cmd) {
  const bool cells = o.orientation == "cell-shape";
  const bool st = o.orientation == "structure-tensor";
  auto given = [&](const char* name) { return cmd.count(name) > 0; };
  if (cells) {
    for (const char* name :
         {"--sigma", "--gradient-sigma", "--angle-unit", "--angle-direction", "--weight", "--min-weight"})
      if (given(name))
        throw Error(
            fmt::format("{} applies to --orientation structure-tensor or angle-map (the director of the "
                        "image itself); for cell shapes the smoothing is --coarse-length",
                        name));
    return;
  }
  for (const char* name : {"--coarse-length", "--min-coverage", "--tensor", "--skeleton"})
    if (given(name))
      throw Error(
          fmt::format("{} applies to --orientation cell-shape only (INPUT is then a label "
                      "image or a simulation); with --orientation {} INPUT is the image "
                      "itself",
                      name, o.orientation));
  if (st)
    for (const char* name : {"--angle-unit", "--angle-direction", "--weight"})
      if (given(name)) throw Error(fmt::format("{} applies to --orientation angle-map only", name));
  if (!st && given("--gradient-sigma")) throw Error("--gradient-sigma applies to --orientation structure-tensor only");
}

analysis::DefectAnalysisResult run_cells(const DefectCliOptions& o, const io::FrameSource& src,
                                         analysis::DefectAnalysisOptions& opts);
void write_results(const DefectCliOptions& o, analysis::DefectAnalysisResult& res, const std::string& description,
                   bool is_simulation);

analysis::DefectAnalysisResult run_image(const DefectCliOptions& o, analysis::DefectAnalysisOptions& opts,
                                         std::string* description) {
  const io::ImageOptions img = input::image_options(o.in);
  if (o.in.first_frame != 0 || o.in.last_frame >= 0)
    throw Error(fmt::format("--first-frame / --last-frame: not available with --orientation {} (use --every, "
                            "or cut the image series)",
                            o.orientation));
  const bool st = o.orientation == "structure-tensor";
  const auto image = io::open_grey_source(o.in.input, img, o.in.every, st ? "grey-level image" : "angle map");
  std::unique_ptr<io::GreySource> weight;
  if (!o.weight.empty()) weight = io::open_grey_source(o.weight, img, 1, "weight image");
  if (weight && weight->n_frames() > 1 && o.in.every > 1)
    weight = io::open_grey_source(o.weight, img, o.in.every, "weight image");
  opts.image.method = analysis::parse_orientation(o.orientation);
  opts.image.sigma = o.sigma;
  opts.image.gradient_sigma = o.gradient_sigma;
  if (!o.angle_unit.empty()) opts.image.angle_unit = analysis::parse_angle_unit(o.angle_unit);
  if (!o.angle_direction.empty()) opts.image.angle_direction = analysis::parse_angle_direction(o.angle_direction);
  opts.image.min_weight = o.min_weight;
  if (o.figure_frame != analysis::kLastFrame && o.figure_frame >= image->n_frames())
    throw Error(fmt::format("--figure-frame {} is beyond the {} frames of '{}'", o.figure_frame, image->n_frames(),
                            o.in.input));
  opts.figure_frame = o.figure_frame;
  *description = image->description();
  return analysis::analyze_image_defects(*image, weight.get(), opts);
}

void run(const DefectCliOptions& o) {
  analysis::DefectAnalysisOptions opts;
  opts.method = o.method == "winding" ? analysis::DefectMethod::winding : analysis::DefectMethod::degenerate;
  opts.max_displacement = o.max_displacement;
  opts.memory = o.memory;
  opts.pair_distance = o.pair_distance;
  opts.persistent_frames = o.persistent_frames;
  analysis::DefectAnalysisResult res;
  std::string description;
  bool is_simulation = false;
  if (o.orientation != "cell-shape") {
    res = run_image(o, opts, &description);
  } else {
    const auto source = input::open_input(o.in);
    is_simulation = source->is_simulation();
    description = source->description();
    res = run_cells(o, *source, opts);
  }
  write_results(o, res, description, is_simulation);
}

analysis::DefectAnalysisResult run_cells(const DefectCliOptions& o, const io::FrameSource& src,
                                         analysis::DefectAnalysisOptions& opts) {
  const io::FrameSource* source = &src;
  opts.nematic.coarse_length = o.coarse_length;
  opts.nematic.min_coverage = o.min_coverage;
  opts.nematic.tensor = analysis::parse_cell_tensor(o.tensor);
  if (o.figure_frame != analysis::kLastFrame && o.figure_frame >= source->n_frames())
    throw Error(fmt::format("--figure-frame {} is beyond the {} frames of '{}'", o.figure_frame, source->n_frames(),
                            o.in.input));
  opts.figure_frame = o.figure_frame;
  return analysis::analyze_defects(*source, opts);
}

void write_results(const DefectCliOptions& o, analysis::DefectAnalysisResult& res, const std::string& description,
                   bool is_simulation) {
  const auto dir = input::output_dir(o.in.out);
  io::OutputBatch batch;  // every table or none (docs/errors.md)
  io::write_csv(res.defects, (dir / "defects.csv").string());
  io::write_csv(res.tracks, (dir / "tracks.csv").string());
  io::write_csv(res.steps, (dir / "defect_steps.csv").string());
  io::write_csv(res.events, (dir / "defect_events.csv").string());
  io::write_csv(res.director, (dir / "director.csv").string());
  io::write_csv(res.contours, (dir / "contours.csv").string());
  res.summary["units"] = input::units_json(o.in, is_simulation);
  res.summary["frames_selected"] = input::selection_json(o.in);
  io::write_json(res.summary, (dir / "summary.json").string());
  for (const std::string& w : res.warnings) std::cerr << "cellfield: warning: " << w << "\n";
  batch.commit();
  const auto& s = res.summary;
  if (!o.in.quiet)
    std::cout << fmt::format(
        "{}: {} frames, {} +1/2 and {} -1/2 detections, {} tracks, {} creations, {} "
        "annihilations, mean +1/2 speed {}\n",
        description, s["n_frames"].dump(), s["n_plus"].dump(), s["n_minus"].dump(), s["n_tracks"].dump(),
        s["n_creations"].dump(), s["n_annihilations"].dump(), s["mean_speed_plus"].dump());
  std::cout.flush();
  if (!o.in.no_figures) run_plot_script("defects", o.in.out, "the tables are complete", o.in.quiet);
}

}  // namespace

void register_analyze_defects(CLI::App& analyze) {
  auto o = std::make_shared<DefectCliOptions>();
  CLI::App* cmd =
      analyze.add_subcommand("defects",
                             "Nematic field of the cell shapes (or of a grey-level or angle image, --orientation), "
                             "+-1/2 defects, their tracks, creation and annihilation (see docs/defects-and-flow.md, "
                             "docs/image-orientation.md)");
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
  cmd->add_option("--memory", o->memory, "frames a defect may go undetected and keep its track")
      ->check(cli::non_negative)
      ->capture_default_str();
  cmd->add_option("--pair-distance", o->pair_distance,
                  "largest +1/2 to -1/2 distance of a creation or annihilation pair, length "
                  "units (default: twice the mean cell radius)")
      ->check(cli::positive);
  cmd->add_option("--persistent-frames", o->persistent_frames,
                  "the *_persistent summary keys count the +1/2 steps of tracks with at least this many "
                  "detections")
      ->check(CLI::Range(2, 1 << 30))
      ->capture_default_str();
  cmd->add_option("--figure-frame,--frame", o->figure_frame, "frame of the director-field figure (default: the last)")
      ->check(cli::non_negative);
  cmd->add_option("--orientation", o->orientation,
                  "where the director comes from: cell-shape (the cells of a label image or a "
                  "simulation), structure-tensor (INPUT is a grey-level image or movie), "
                  "angle-map (INPUT is an angle image); docs/image-orientation.md")
      ->check(CLI::IsMember({"cell-shape", "structure-tensor", "angle-map"}))
      ->capture_default_str();
  cmd->add_option("--sigma", o->sigma,
                  "image orientation: standard deviation of the Gaussian window, length units "
                  "(the structure tensor's integration scale, the angle map's coarse-graining; "
                  "default 5 pixels; set it to about the scale of the texture, e.g. a cell "
                  "radius; 0 = no smoothing, angle maps only)")
      ->check(cli::non_negative);
  cmd->add_option("--gradient-sigma", o->gradient_sigma,
                  "structure tensor: standard deviation of the Gaussian pre-smoothing before "
                  "the image is differentiated, length units (default 1 pixel; 0 = none)")
      ->check(cli::non_negative);
  cmd->add_option("--angle-unit", o->angle_unit, "angle map: unit of its values, rad or deg (required with angle-map)")
      ->check(CLI::IsMember({"rad", "deg"}));
  cmd->add_option("--angle-direction", o->angle_direction,
                  "angle map: ccw (angles turn counterclockwise on screen, row 0 at the top: "
                  "the usual convention of image-analysis software) or cw (clockwise: cellfield's "
                  "director.csv); required with angle-map")
      ->check(CLI::IsMember({"ccw", "cw"}));
  cmd->add_option("--weight", o->weight,
                  "angle map: an image of weights (coherence, retardance; >= 0) of the same size, "
                  "one frame for all or one per frame (default: 1 everywhere)");
  cmd->add_option("--min-weight", o->min_weight,
                  "image orientation: points whose local weight (structure tensor: energy tr J; "
                  "angle map: smoothed weight) is below this fraction of its frame mean are not "
                  "searched for defects")
      ->check(CLI::Range(0.0, 0.999999))
      ->capture_default_str();
  cmd->callback([o, cmd]() {
    check_orientation_options(*o, *cmd);
    // NaN means "the default" inside; given on the command line it is refused.
    if (cmd->count("--coarse-length") > 0 && std::isnan(o->coarse_length))
      throw Error("--coarse-length must be a finite number, got nan");
    run(*o);
  });
}

}  // namespace cellfield::apps
