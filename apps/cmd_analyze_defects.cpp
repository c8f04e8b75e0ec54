// `cellfield analyze defects`: nematic field, +-1/2 defects, their tracks,
// creation / annihilation events and statistics (docs/defects-and-flow.md).
// Also defines the figure helper shared by the other analysis II apps.
#include <fmt/format.h>
#include <sys/wait.h>

#include <CLI/CLI.hpp>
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
#include "analysis2_common.hpp"
#include "plot.hpp"
#include "subcommands.hpp"


namespace cellfield::apps {

namespace analysis2 {

void make_figures(const std::string& subcommand, const std::string& out) {
  run_plot_script(subcommand, out, "the tables are complete");
}

std::filesystem::path output_dir(const std::string& out) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec || !std::filesystem::is_directory(out))
    throw Error(fmt::format("cannot create output folder '{}'", out), ExitCode::runtime);
  return std::filesystem::path(out);
}

// Options every analysis II app shares: the input and its units.
// InputOptions: analysis2_common.hpp

void add_input_options(CLI::App* cmd, InputOptions& o) {
  cmd->add_option("INPUT", o.input,
                  "cellfield trajectory (.h5), label image stack (.tif), file.h5:/dataset, or a "
                  "folder of numbered label images")
      ->required();
  cmd->add_option("--out", o.out, "output folder (created if needed)")->required();
  cmd->add_option("--pixel-size", o.pixel_size, "image input: length units per pixel")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--frame-interval", o.frame_interval, "image input: time units per frame")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--max-pixels", o.max_pixels, "image input: refuse frames of more than N pixels (default 2^26 = 8192 x 8192; about 16 bytes of memory per pixel)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--skeleton", o.skeleton, "image input is a membrane skeleton");
  cmd->add_flag("--no-figures", o.no_figures, "write tables only");
}

std::unique_ptr<io::FrameSource> open_input(const InputOptions& o) {
  io::ImageOptions img;
  img.pixel_size = o.pixel_size;
  img.frame_interval = o.frame_interval;
  img.skeleton = o.skeleton;
  img.max_pixels = o.max_pixels;
  return io::open_frame_source(o.input, img);
}

}  // namespace analysis2

namespace {

struct DefectCliOptions {
  analysis2::InputOptions in;
  double coarse_length = io::kNaN;
  std::string tensor = "auto";
  std::string method = "degenerate";
  double max_displacement = io::kNaN;
  int memory = 3;
  double pair_distance = io::kNaN;
  int figure_frame = 0;
};

void run(const DefectCliOptions& o) {
  const auto source = analysis2::open_input(o.in);
  analysis::DefectAnalysisOptions opts;
  opts.nematic.coarse_length = o.coarse_length;
  opts.nematic.tensor = analysis::parse_cell_tensor(o.tensor);
  opts.method = o.method == "winding" ? analysis::DefectMethod::winding
                                      : analysis::DefectMethod::degenerate;
  opts.max_displacement = o.max_displacement;
  opts.memory = o.memory;
  opts.pair_distance = o.pair_distance;
  if (o.figure_frame >= source->n_frames())
    throw Error(fmt::format("--figure-frame {} is beyond the {} frames of '{}'", o.figure_frame,
                            source->n_frames(), o.in.input));
  opts.figure_frame = o.figure_frame;
  const analysis::DefectAnalysisResult res = analysis::analyze_defects(*source, opts);

  const auto dir = analysis2::output_dir(o.in.out);
  io::write_csv(res.defects, (dir / "defects.csv").string());
  io::write_csv(res.tracks, (dir / "tracks.csv").string());
  io::write_csv(res.steps, (dir / "defect_steps.csv").string());
  io::write_csv(res.events, (dir / "defect_events.csv").string());
  io::write_csv(res.director, (dir / "director.csv").string());
  io::write_csv(res.contours, (dir / "contours.csv").string());
  io::write_json(res.summary, (dir / "summary.json").string());
  const auto& s = res.summary;
  std::cout << fmt::format(
      "{}: {} frames, {} +1/2 and {} -1/2 detections, {} tracks, {} creations, {} "
      "annihilations, mean +1/2 speed {}\n",
      source->description(), s["n_frames"].dump(), s["n_plus"].dump(), s["n_minus"].dump(),
      s["n_tracks"].dump(), s["n_creations"].dump(), s["n_annihilations"].dump(),
      s["mean_speed_plus"].dump());
  std::cout.flush();
  if (!o.in.no_figures) analysis2::make_figures("defects", o.in.out);
}

}  // namespace

void register_analyze_defects(CLI::App& analyze) {
  auto o = std::make_shared<DefectCliOptions>();
  CLI::App* cmd = analyze.add_subcommand(
      "defects",
      "Nematic field of the cell shapes, +-1/2 defects, their tracks, creation and annihilation "
      "(see docs/defects-and-flow.md)");
  analysis2::add_input_options(cmd, o->in);
  cmd->add_option("--coarse-length", o->coarse_length,
                  "standard deviation of the Gaussian coarse-graining of the nematic field, "
                  "length units (default: the mean cell radius sqrt(<A>/pi); 0 = none)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--tensor", o->tensor,
                  "per-cell tensor: shape (phase-field gradients, MODEL.md), moment (second "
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
      ->check(CLI::PositiveNumber);
  cmd->add_option("--memory", o->memory,
                  "frames a defect may go undetected and keep its track")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--pair-distance", o->pair_distance,
                  "largest +1/2 to -1/2 distance of a creation or annihilation pair, length "
                  "units (default: twice the mean cell radius)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--figure-frame", o->figure_frame, "frame of the director-field figure")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->callback([o]() { run(*o); });
}

}  // namespace cellfield::apps
