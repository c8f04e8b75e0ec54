// FrameSource over segmented images, and the dispatch between trajectories and
// images.
#include <fmt/format.h>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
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
    return fmt::format("{} label images '{}' ({} frame{}, {}x{} pixels, pixel size {})", i.kind,
                       input_, i.n_frames, i.n_frames == 1 ? "" : "s", i.nx, i.ny,
                       opts_.pixel_size);
  }

 private:
  std::string input_;
  ImageOptions opts_;
  LabelStack stack_;
};

}  // namespace

std::unique_ptr<FrameSource> open_image_source(const std::string& input, const ImageOptions& opts) {
  if (!(opts.pixel_size > 0) || !(opts.frame_interval > 0))
    throw Error(fmt::format("--pixel-size and --frame-interval must be positive (got {} and {})",
                            opts.pixel_size, opts.frame_interval));
  return std::make_unique<ImageFrameSource>(input, opts);
}

std::unique_ptr<FrameSource> open_frame_source(const std::string& input, const ImageOptions& opts) {
  if (is_cellfield_trajectory(input)) return open_trajectory_source(input);
  return open_image_source(input, opts);
}

}  // namespace cellfield::io
