// `cellfield analyze confinement`: radial and orthoradial velocity about a
// centre, averaged over angle (kymographs), angular velocity of the monolayer,
// coordination statistics without the cells at the wall
// (docs/defects-and-flow.md).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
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

struct ConfinementCliOptions {
  input::InputOptions in;
  std::string centre;
  double dr = io::kNaN;
  double spacing = io::kNaN;
};

analysis::Vec2 parse_centre(const std::string& s) {
  const auto comma = s.find(',');
  try {
    if (comma == std::string::npos) throw std::invalid_argument("no comma");
    std::size_t p1 = 0, p2 = 0;
    const std::string a = s.substr(0, comma), b = s.substr(comma + 1);
    const double x = std::stod(a, &p1), y = std::stod(b, &p2);
    if (p1 != a.size() || p2 != b.size() || !std::isfinite(x) || !std::isfinite(y))
      throw std::invalid_argument("trailing characters");
    return {x, y};
  } catch (const std::exception&) {
    throw Error(fmt::format("--center '{}': expected X,Y in length units, e.g. 50,50", s));
  }
}

void run(const ConfinementCliOptions& o) {
  const auto source = input::open_input(o.in);
  analysis::ConfinementOptions opts;
  if (!o.centre.empty()) opts.centre = parse_centre(o.centre);
  opts.dr = o.dr;
  opts.spacing = o.spacing;
  analysis::ConfinementResult res = analysis::analyze_confinement(*source, opts);
  const auto dir = input::output_dir(o.in.out);
  io::OutputBatch batch;  // every table or none (docs/errors.md)
  io::write_csv(res.kymograph, (dir / "kymograph.csv").string());
  io::write_csv(res.rotation, (dir / "angular_velocity.csv").string());
  io::write_csv(res.profile, (dir / "radial_profile.csv").string());
  res.summary["units"] = input::units_json(o.in, source->is_simulation());
  res.summary["frames_selected"] = input::selection_json(o.in);
  io::write_json(res.summary, (dir / "summary.json").string());
  batch.commit();
  const auto& s = res.summary;
  if (!o.in.quiet)
    std::cout << fmt::format("{}: {} frames with velocities, centre {}, mean angular velocity {}\n",
                             source->description(), s["n_frames_used"].dump(), s["centre"].dump(),
                             s["mean_angular_velocity"].dump());
  std::cout.flush();
  if (!o.in.no_figures) run_plot_script("confinement", o.in.out, "the tables are complete", o.in.quiet);
}

}  // namespace

void register_analyze_confinement(CLI::App& analyze) {
  auto o = std::make_shared<ConfinementCliOptions>();
  CLI::App* cmd =
      analyze.add_subcommand("confinement",
                             "Kymographs of radial and orthoradial velocity, angular velocity, coordination without "
                             "wall cells (see docs/defects-and-flow.md)");
  input::add_input_options(cmd, o->in);
  cmd->add_option("--center", o->centre,
                  "centre X,Y in length units (default: centroid of the confinement mask, else "
                  "the centre of the box)");
  cmd->add_option("--dr", o->dr, "radial bin width, length units (default: half the mean cell radius)")
      ->check(cli::positive);
  cmd->add_option("--spacing", o->spacing,
                  "spacing of the velocity grid, length units (default: a quarter of the mean "
                  "cell radius)")
      ->check(cli::positive);
  cmd->callback([o]() { run(*o); });
}

}  // namespace cellfield::apps
