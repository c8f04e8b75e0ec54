#pragma once
// Grey-level (intensity), angle and weight images: frames of pixel values in
// the containers label images use (TIFF pages, PNG, .npy, file.h5:/dataset,
// folders; docs/input-images.md), for analyses that work on the image itself
// rather than on a segmentation (docs/image-orientation.md).
#include <cstdint>
#include <memory>
#include <string>

#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"

namespace cellfield::io {

class GreySource {
 public:
  virtual ~GreySource() = default;
  virtual int n_frames() const = 0;
  // Frame k's pixel values as stored (no range check); throws InputError
  // naming the file and frame when it cannot be read.
  virtual GreyImage read(int k) const = 0;
  virtual double time(int k) const = 0;   // time units
  virtual double pixel_size() const = 0;  // length units per pixel
  // Names the input in messages, e.g. "'movie.tif'" or "angles".
  virtual std::string name() const = 0;
  virtual std::string description() const = 0;
};

// The frames of `input` (every `every`-th one: frames 0, every, 2 every, ...;
// times are the original frames' times), pixel size, frame interval and the
// frame-size limit from `opts` (its skeleton flag is ignored). `what` names
// the kind of image in the description ("grey-level image").
std::unique_ptr<GreySource> open_grey_source(const std::string& input, const ImageOptions& opts, int every = 1,
                                             const std::string& what = "grey-level image");

}  // namespace cellfield::io
