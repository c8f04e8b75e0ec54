#include "input_options.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <system_error>
#include <vector>

#include "cellfield/io/error.hpp"
#include "cli_checks.hpp"

namespace cellfield::apps::input {

namespace {

// Frames first, first + every, ... <= last of another source; times and
// identities are the original ones.
class SliceSource final : public io::FrameSource {
 public:
  SliceSource(std::unique_ptr<io::FrameSource> inner, int first, int last, int every)
      : inner_(std::move(inner)), first_(first), last_(last), every_(every) {}
  int n_frames() const override { return (last_ - first_) / every_ + 1; }
  io::Frame read(int k) const override { return inner_->read(first_ + k * every_); }
  bool is_simulation() const override { return inner_->is_simulation(); }
  std::string description() const override {
    std::string d = inner_->description();
    if (first_ > 0 || last_ < inner_->n_frames() - 1) d += fmt::format(", frames {} to {}", first_, last_);
    if (every_ > 1) d += fmt::format(", every {}th frame", every_);
    return d;
  }

 private:
  std::unique_ptr<io::FrameSource> inner_;
  int first_, last_, every_;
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

nlohmann::json selection_json(const InputOptions& o) {
  return {{"first", o.first_frame}, {"last", o.last_frame}, {"every", std::max(o.every, 1)}};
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
  cmd->add_option("--first-frame", o.first_frame,
                  "read from this frame on (0 = the first), e.g. to leave out a run's transient")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--last-frame", o.last_frame, "read up to this frame (default: the last)")
      ->check(CLI::NonNegativeNumber);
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
  return select_frames(io::open_frame_source(o.input, img), o);
}

std::unique_ptr<io::FrameSource> select_frames(std::unique_ptr<io::FrameSource> source, const InputOptions& o) {
  const int n = source->n_frames();
  if (o.every <= 1 && o.first_frame == 0 && o.last_frame < 0) return source;
  const int last = o.last_frame < 0 ? n - 1 : o.last_frame;
  if (o.first_frame > n - 1)
    throw Error(fmt::format("--first-frame {}: {} has {} frames (0 to {})", o.first_frame, o.input, n, n - 1));
  if (last > n - 1)
    throw Error(fmt::format("--last-frame {}: {} has {} frames (0 to {})", last, o.input, n, n - 1));
  if (last < o.first_frame)
    throw Error(fmt::format("--last-frame {} is before --first-frame {}", last, o.first_frame));
  return std::make_unique<SliceSource>(std::move(source), o.first_frame, last, std::max(o.every, 1));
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
