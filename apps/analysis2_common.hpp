#pragma once
// Input options and helpers shared by `analyze defects`, `analyze flow` and
// `analyze confinement` (defined in cmd_analyze_defects.cpp).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"

namespace cellfield::apps::analysis2 {

struct InputOptions {
  std::string input;
  std::string out;
  double pixel_size = 1.0;
  double frame_interval = 1.0;
  std::int64_t max_pixels = io::kDefaultMaxImagePixels;
  bool skeleton = false;
  bool no_figures = false;
};

void add_input_options(CLI::App* cmd, InputOptions& o);
std::unique_ptr<io::FrameSource> open_input(const InputOptions& o);
std::filesystem::path output_dir(const std::string& out);
void make_figures(const std::string& subcommand, const std::string& out);

}  // namespace cellfield::apps::analysis2
