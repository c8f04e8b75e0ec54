#pragma once
// The input options every subcommand that reads frames shares (analyze cells,
// defects, flow, confinement; export-vtk): the input and its units, the output
// folder, and the helpers that open the one and create the other.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"

namespace cellfield::apps::input {

struct InputOptions {
  std::string input;
  std::string out;
  // As given: a number with an optional unit ("0.65um", "10 min"); parsed
  // by open_input (the number is kept in that unit, the unit recorded).
  std::string pixel_size = "1";
  std::string frame_interval = "1";
  std::int64_t max_pixels = io::kDefaultMaxImagePixels;
  bool skeleton = false;
  bool no_figures = false;
  bool quiet = false;  // analysis: no summary line, no "wrote" lines of the figures
  int every = 1;       // analyse every N-th frame (1 = all)
  int first_frame = 0;  // frames before it are left out (e.g. a run's transient)
  int last_frame = -1;  // frames after it are left out (-1: up to the last)
};

// INPUT, --out, --pixel-size, --frame-interval, --max-pixels, --skeleton,
// --first-frame, --last-frame and, with `analysis`, --no-figures, -q and
// --every (export-vtk has its own --every).
void add_input_options(CLI::App* cmd, InputOptions& o, bool analysis = true);
// The input, reduced to frames first, first + every, first + 2 every, ... up to
// last (--first-frame, --every, --last-frame); an empty selection is an error
// naming the option.
std::unique_ptr<io::FrameSource> open_input(const InputOptions& o);
// The same selection applied to a source opened otherwise (the Python module's
// arrays); errors name o.input.
std::unique_ptr<io::FrameSource> select_frames(std::unique_ptr<io::FrameSource> source, const InputOptions& o);
// Pixel size, frame interval, skeleton flag and frame-size limit as parsed
// from the options (errors name --pixel-size / --frame-interval).
io::ImageOptions image_options(const InputOptions& o);
// {"length": ..., "time": ...}: the units of every length and time in the
// outputs (for image input: those of --pixel-size / --frame-interval, or
// "length units" / "time units" when none was given; simulations: "length
// units" / "time units" of the model).
nlohmann::json units_json(const InputOptions& o, bool is_simulation);
// {"first": ..., "last": ... (-1: the input's last), "every": ...}: the frames
// --first-frame, --last-frame and --every selected.
nlohmann::json selection_json(const InputOptions& o);
// Creates `out` (and `sub` below it when given); a runtime error names the folder.
std::filesystem::path output_dir(const std::string& out, const std::string& sub = "");

}  // namespace cellfield::apps::input
