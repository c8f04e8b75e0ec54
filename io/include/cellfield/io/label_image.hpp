#pragma once
// Segmented microscopy data -> Frames.
//
// A label image holds one non-negative integer per pixel: 0 is background or
// membrane (gaps between cells are normal), every other value is one cell. A
// skeleton image (1-pixel membranes non-zero, cells 0, as Tissue Analyzer
// writes) is turned into labels by 4-connected components of its zero pixels.
// Supported containers: TIFF (single page, or multi-page = time series;
// 8/16/32/64-bit integers, or float images holding integral values), PNG
// (8/16-bit grey or palette), an HDF5 dataset `file.h5:/path` (2-D, or 3-D =
// time series with time as the slowest index) and a folder of numbered images.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cellfield/io/frame.hpp"
#include "cellfield/io/frame_source.hpp"

namespace cellfield::io {

// Row-major: labels[row * nx + column]; row = y, column = x.
struct LabelImage {
  int nx = 0;
  int ny = 0;
  std::vector<std::uint32_t> labels;

  std::uint32_t at(int x, int y) const { return labels[std::size_t(y) * nx + x]; }
};

// Pixel values as stored, unchecked (grey-level, angle or weight images),
// row-major like LabelImage.
struct GreyImage {
  int nx = 0;
  int ny = 0;
  std::vector<double> values;

  double at(int x, int y) const { return values[std::size_t(y) * nx + x]; }
};

// Margin (pixels) of -1 around each label's bounding box in its Frame patch, so
// that the phi = 0 contour closes inside the patch.
inline constexpr int kLabelPatchMargin = 2;

// Number of frames and their size, from the headers only (no pixel data read).
struct ImageStackInfo {
  int nx = 0;
  int ny = 0;
  int n_frames = 0;
  std::string kind;  // "TIFF", "PNG", "HDF5", "NumPy", "folder"
  // Where the axes of a TIFF stack came from: "ImageJ" or "OME" metadata
  // (Z and channel axes refused, T = frames), or "" (pages = frames).
  std::string axes;
};

// An opened container of label frames. Throws InputError naming the file (and
// frame) for unreadable data, unsupported pixel types, non-integral values and
// frames of different sizes.
class LabelStack {
 public:
  // Refuses (InputError, from the headers) frames of more than `max_pixels`
  // pixels, stating the memory they would need.
  explicit LabelStack(const std::string& input, std::int64_t max_pixels = kDefaultMaxImagePixels);
  ~LabelStack();
  LabelStack(const LabelStack&) = delete;
  LabelStack& operator=(const LabelStack&) = delete;

  const ImageStackInfo& info() const { return info_; }
  // Raw pixel values, no skeleton conversion. Not thread-safe (an open TIFF
  // stack is kept between calls): read from one thread.
  LabelImage read(int k) const;
  // The same frame's pixel values as doubles, with no label check (the
  // container, size and frame checks are the same).
  GreyImage read_values(int k) const;

 private:
  template <class P>
  void read_pixels(int k, int* nx, int* ny, std::vector<P>* out) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  ImageStackInfo info_;
};

// All frames of `input`.
std::vector<LabelImage> read_label_stack(const std::string& input);
// Exactly one 2-D image; throws InputError when `input` holds a time series or
// 3-D data.
LabelImage read_label_image(const std::string& input);

// Heuristic used when the caller did not say: a binary image (values {0, v})
// whose non-zero pixels form thin lines enclosing at least two regions.
bool looks_like_skeleton(const LabelImage& image);
// 4-connected components of the zero pixels, numbered 1.. in raster order of
// their first pixel; membrane pixels become 0.
LabelImage skeleton_to_labels(const LabelImage& skeleton);

// One Frame: a +1/-1 indicator patch per label (bounding box plus margin).
// grid.periodic = false, grid.h = pixel_size, time = index * frame_interval.
// Throws InputError (naming `source` and the frame) when the image holds no
// cell, a single label, or a label above 2^31 - 1. Labels need not be
// contiguous: each distinct value is one cell, cells sorted by label.
Frame frame_from_labels(const LabelImage& image, const ImageOptions& opts, int index, const std::string& source);

// FrameSource over a label container (skeletons converted per options).
std::unique_ptr<FrameSource> open_image_source(const std::string& input, const ImageOptions& opts = {});

// Writers, for exporting labels and building test inputs. Pixel values are
// written as given (doubles converted to the sample type).
enum class TiffSample { u8, u16, u32, f32, f64 };
void write_tiff_stack(const std::string& path, int nx, int ny, const std::vector<std::vector<double>>& frames,
                      TiffSample sample);
// One page per frame, each with its own size.
void write_label_tiff(const std::string& path, const std::vector<LabelImage>& frames);
void write_label_png(const std::string& path, const LabelImage& image, int bit_depth = 16);

}  // namespace cellfield::io
