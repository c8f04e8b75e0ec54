#pragma once
// The input options every subcommand that reads frames shares (analyze cells,
// defects, flow, confinement; export-vtk): the input and its units, the output
// folder, and the helpers that open the one and create the other.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"

namespace cellfield::apps::input {

struct InputOptions {
  std::string input;
  std::string out;
  double pixel_size = 1.0;
  double frame_interval = 1.0;
  std::int64_t max_pixels = io::kDefaultMaxImagePixels;
  bool skeleton = false;
  bool no_figures = false;
  bool quiet = false;  // analysis: no summary line, no "wrote" lines of the figures
  int every = 1;  // analyse every N-th frame (1 = all)
};

// INPUT, --out, --pixel-size, --frame-interval, --max-pixels, --skeleton and,
// with `analysis`, --no-figures, -q and --every (export-vtk has its own --every).
void add_input_options(CLI::App* cmd, InputOptions& o, bool analysis = true);
// The input, reduced to every o.every-th frame (frames 0, every, 2 every, ...).
std::unique_ptr<io::FrameSource> open_input(const InputOptions& o);
// Creates `out` (and `sub` below it when given); a runtime error names the folder.
std::filesystem::path output_dir(const std::string& out, const std::string& sub = "");

}  // namespace cellfield::apps::input
