// FrameSource over segmented images, and the dispatch between trajectories and
// images.
#include <fmt/format.h>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/grey_source.hpp"
#include "cellfield/io/label_image.hpp"

namespace cellfield::io {

namespace {

class ImageFrameSource final : public FrameSource {
 public:
  ImageFrameSource(const std::string& input, const ImageOptions& opts)
      : input_(input), opts_(opts), stack_(input, opts.max_pixels) {}

  int n_frames() const override { return stack_.info().n_frames; }

  Frame read(int k) const override {
    LabelImage img = stack_.read(k);
    if (opts_.skeleton || looks_like_skeleton(img)) img = skeleton_to_labels(img);
    return frame_from_labels(img, opts_, k, input_);
  }

  bool is_simulation() const override { return false; }

  std::string description() const override {
    const auto& i = stack_.info();
    return fmt::format("{} label images '{}' ({} frame{}, {}x{} pixels, pixel size {})", i.kind, input_, i.n_frames,
                       i.n_frames == 1 ? "" : "s", i.nx, i.ny, opts_.pixel_size);
  }

 private:
  std::string input_;
  ImageOptions opts_;
  LabelStack stack_;
};

class ImageGreySource final : public GreySource {
 public:
  ImageGreySource(const std::string& input, const ImageOptions& opts, int every, const std::string& what)
      : input_(input), opts_(opts), every_(every), what_(what), stack_(input, opts.max_pixels) {}

  int n_frames() const override { return (stack_.info().n_frames + every_ - 1) / every_; }
  GreyImage read(int k) const override { return stack_.read_values(k * every_); }
  double time(int k) const override { return double(k) * every_ * opts_.frame_interval; }
  double pixel_size() const override { return opts_.pixel_size; }
  std::string name() const override { return fmt::format("'{}'", input_); }

  std::string description() const override {
    const auto& i = stack_.info();
    return fmt::format("{} {} '{}' ({} frame{}, {}x{} pixels, pixel size {}{})", i.kind, what_, input_, i.n_frames,
                       i.n_frames == 1 ? "" : "s", i.nx, i.ny, opts_.pixel_size,
                       every_ > 1 ? fmt::format(", every {}th frame", every_) : std::string());
  }

 private:
  std::string input_;
  ImageOptions opts_;
  int every_;
  std::string what_;
  LabelStack stack_;
};

}  // namespace

std::unique_ptr<GreySource> open_grey_source(const std::string& input, const ImageOptions& opts, int every,
                                             const std::string& what) {
  if (!(opts.pixel_size > 0) || !(opts.frame_interval > 0))
    throw Error(fmt::format("--pixel-size and --frame-interval must be positive (got {} and {})", opts.pixel_size,
                            opts.frame_interval));
  if (every < 1) throw Error(fmt::format("--every must be at least 1, got {}", every));
  if (is_cellfield_trajectory(input))
    throw InputError(
        fmt::format("'{}' is a cellfield trajectory, not an image: the orientation of a simulation comes from "
                    "its cells (leave out --orientation)",
                    input));
  return std::make_unique<ImageGreySource>(input, opts, every, what);
}

std::unique_ptr<FrameSource> open_image_source(const std::string& input, const ImageOptions& opts) {
  if (!(opts.pixel_size > 0) || !(opts.frame_interval > 0))
    throw Error(fmt::format("--pixel-size and --frame-interval must be positive (got {} and {})", opts.pixel_size,
                            opts.frame_interval));
  return std::make_unique<ImageFrameSource>(input, opts);
}

std::unique_ptr<FrameSource> open_frame_source(const std::string& input, const ImageOptions& opts) {
  if (is_cellfield_trajectory(input)) return open_trajectory_source(input);
  return open_image_source(input, opts);
}

}  // namespace cellfield::io
