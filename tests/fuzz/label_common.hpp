#pragma once
// What the label-image fuzz targets do with an input once its bytes are on
// disk: open it as a LabelStack with a small pixel limit, read up to 4 frames,
// detect / convert skeletons and build Frames. cellfield::Error is the expected
// answer to bad bytes; anything else escaping, and any sanitizer report, is a
// finding.
#include <algorithm>
#include <cstdint>
#include <string>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"
#include "fuzz_file.hpp"

namespace cellfield_fuzz {

inline void exercise_label_input(const std::string& input) {
  try {
    // A small pixel limit keeps each input cheap; the limit itself is tested.
    cellfield::io::LabelStack stack(input, std::int64_t(1) << 20);
    const int n = std::min(stack.info().n_frames, 4);
    for (int k = 0; k < n; ++k) {
      cellfield::io::LabelImage img = stack.read(k);
      if (cellfield::io::looks_like_skeleton(img)) img = cellfield::io::skeleton_to_labels(img);
      try {
        (void)cellfield::io::frame_from_labels(img, {}, k, input);
      } catch (const cellfield::InputError&) {
      }
    }
  } catch (const cellfield::Error&) {
  }
}

}  // namespace cellfield_fuzz
