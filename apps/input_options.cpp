#include "input_options.hpp"

#include <fmt/format.h>

#include <cmath>
#include <system_error>
#include <vector>

#include "cellfield/io/error.hpp"
#include "cli_checks.hpp"

namespace cellfield::apps::input {

namespace {

// Every n-th frame of another source; times and identities are the original ones.
class StrideSource final : public io::FrameSource {
 public:
  StrideSource(std::unique_ptr<io::FrameSource> inner, int every) : inner_(std::move(inner)), every_(every) {}
  int n_frames() const override { return (inner_->n_frames() + every_ - 1) / every_; }
  io::Frame read(int k) const override { return inner_->read(k * every_); }
  bool is_simulation() const override { return inner_->is_simulation(); }
  std::string description() const override {
    return fmt::format("{}, every {}th frame", inner_->description(), every_);
  }

 private:
  std::unique_ptr<io::FrameSource> inner_;
  int every_;
};

// "0.65um" -> (0.65, "um"); the unit must be one of `units` (aliases map to
// the first spelling of their entry); none -> `none`.
struct Quantity {
  double value;
  std::string unit;
};

Quantity parse_quantity(const std::string& option, const std::string& text,
                        const std::vector<std::vector<std::string>>& units, const std::string& none) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0)
    throw Error(fmt::format("{} '{}': expected a number with an optional unit, e.g. {}", option, text,
                            option == "--pixel-size" ? "0.65um" : "10min"));
  if (!std::isfinite(v) || !(v > 0)) throw Error(fmt::format("{}: must be a positive number, got {}", option, text));
  std::string u = text.substr(used);
  u.erase(0, u.find_first_not_of(' '));
  if (u.empty()) return {v, none};
  std::string known;
  for (const auto& names : units) {
    for (const auto& n : names)
      if (u == n) return {v, names.front()};
    known += (known.empty() ? "" : ", ") + names.front();
  }
  throw Error(fmt::format("{} '{}': unknown unit '{}' (expected one of {})", option, text, u, known));
}

const std::vector<std::vector<std::string>> kLengthUnits{
    {"nm"}, {"um", "µm", "micron", "microns"}, {"mm"}, {"m"}, {"px", "pixel", "pixels"}};
const std::vector<std::vector<std::string>> kTimeUnits{
    {"ms"}, {"s", "sec"}, {"min"}, {"h", "hr", "hour", "hours"}, {"frame", "frames"}};

}  // namespace

nlohmann::json units_json(const InputOptions& o, bool is_simulation) {
  if (is_simulation) return {{"length", "length units"}, {"time", "time units"}};
  return {{"length", parse_quantity("--pixel-size", o.pixel_size, kLengthUnits, "length units").unit},
          {"time", parse_quantity("--frame-interval", o.frame_interval, kTimeUnits, "time units").unit}};
}

void add_input_options(CLI::App* cmd, InputOptions& o, bool analysis) {
  cmd->add_option("INPUT", o.input,
                  "cellfield trajectory (.h5), label image (.tif/.png), TIFF stack, NumPy array (.npy), "
                  "file.h5:/dataset, or a folder of numbered images")
      ->required();
  cmd->add_option("--out", o.out, "output folder (created if needed)")->required();
  cmd->add_option("--pixel-size", o.pixel_size,
                  "image input: length per pixel, with an optional unit (0.65um; nm, um, mm, m, px); "
                  "lengths in the outputs are in that unit")
      ->capture_default_str();
  cmd->add_option("--frame-interval", o.frame_interval,
                  "image input: time per frame, with an optional unit (10min; ms, s, min, h); "
                  "times in the outputs are in that unit")
      ->capture_default_str();
  cmd->add_option("--max-pixels", o.max_pixels,
                  "image input: refuse frames of more than N pixels (default 2^26 = 8192 x 8192; about 16 "
                  "bytes of memory per pixel)")
      ->check(cli::positive);
  cmd->add_flag("--skeleton", o.skeleton,
                "image input is a membrane skeleton (non-zero membranes on zero cells); "
                "otherwise binary skeletons are auto-detected");
  if (analysis) {
    cmd->add_flag("--no-figures", o.no_figures, "write tables only");
    cmd->add_flag("-q,--quiet", o.quiet, "print nothing but warnings and errors");
    cmd->add_option("--every", o.every,
                    "analyse every N-th frame (frame interval N times the input's; speeds and rates "
                    "are measured over that interval)")
        ->check(cli::positive)
        ->capture_default_str();
  }
}

io::ImageOptions image_options(const InputOptions& o) {
  io::ImageOptions img;
  img.pixel_size = parse_quantity("--pixel-size", o.pixel_size, kLengthUnits, "").value;
  img.frame_interval = parse_quantity("--frame-interval", o.frame_interval, kTimeUnits, "").value;
  img.skeleton = o.skeleton;
  img.max_pixels = o.max_pixels;
  return img;
}

std::unique_ptr<io::FrameSource> open_input(const InputOptions& o) {
  const io::ImageOptions img = image_options(o);
  auto source = io::open_frame_source(o.input, img);
  if (o.every <= 1) return source;
  return std::make_unique<StrideSource>(std::move(source), o.every);
}

std::filesystem::path output_dir(const std::string& out, const std::string& sub) {
  const std::filesystem::path dir(out);
  const std::filesystem::path target = sub.empty() ? dir : dir / sub;
  std::error_code ec;
  std::filesystem::create_directories(target, ec);
  if (ec || !std::filesystem::is_directory(target))
    throw Error(fmt::format("cannot create output folder '{}'", target.string()), ExitCode::runtime);
  return dir;
}

}  // namespace cellfield::apps::input
