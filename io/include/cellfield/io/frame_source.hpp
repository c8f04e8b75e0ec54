#pragma once
// One entry point for every kind of input the analysis accepts: a cellfield
// HDF5 trajectory, or segmented microscopy data (label images, stacks, folders,
// HDF5 datasets). Each yields Frames; the analysis never asks which kind.
#include <cstdint>
#include <memory>
#include <string>

#include "cellfield/io/frame.hpp"

namespace cellfield::io {

// Largest image frame read by default: 2^26 pixels (8192 x 8192). Reading and
// analysing a frame takes about kImageBytesPerPixel bytes per pixel, so this
// caps one frame near 1 GiB; larger images are refused from their header,
// before any pixel is read (the apps raise it with --max-pixels).
inline constexpr std::int64_t kDefaultMaxImagePixels = std::int64_t(1) << 26;
inline constexpr int kImageBytesPerPixel = 16;

// Physical units for image input (simulations carry their own).
struct ImageOptions {
  double pixel_size = 1.0;      // length units per pixel
  double frame_interval = 1.0;  // time units per frame
  bool skeleton = false;        // input is a membrane skeleton, not labels (auto-detected when false)
  std::int64_t max_pixels = kDefaultMaxImagePixels;  // per frame; larger images are refused
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual int n_frames() const = 0;
  virtual Frame read(int k) const = 0;     // throws InputError naming the file and frame
  virtual bool is_simulation() const = 0;  // identities are kept across frames
  virtual std::string description() const = 0;
};

// A cellfield trajectory (implemented in trajectory.cpp).
std::unique_ptr<FrameSource> open_trajectory_source(const std::string& path);

// Any supported input: dispatches on the file (cellfield trajectory or image).
std::unique_ptr<FrameSource> open_frame_source(const std::string& input, const ImageOptions& opts = {});

// True when `path` is an HDF5 file written by cellfield's trajectory writer.
bool is_cellfield_trajectory(const std::string& path);

}  // namespace cellfield::io
