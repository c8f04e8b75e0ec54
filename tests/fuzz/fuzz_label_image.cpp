// libFuzzer target: the label-image readers (TIFF, PNG) and the conversion of
// a label image into a Frame. The bytes go to a temporary file named .png when
// they start with the PNG signature, .tif otherwise. Any exception other than
// cellfield::Error, and any sanitizer report, is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string base = "/tmp/cellfield-fuzz-label-" + std::to_string(::getpid());
  const bool png = size >= 8 && std::memcmp(data, "\x89PNG\r\n\x1a\n", 8) == 0;
  const std::string path = base + (png ? ".png" : ".tif");
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  } else {
    return 0;
  }
  try {
    // A small pixel limit keeps each input cheap; the limit itself is tested.
    cellfield::io::LabelStack stack(path, std::int64_t(1) << 20);
    const int n = std::min(stack.info().n_frames, 4);
    for (int k = 0; k < n; ++k) {
      cellfield::io::LabelImage img = stack.read(k);
      if (cellfield::io::looks_like_skeleton(img)) img = cellfield::io::skeleton_to_labels(img);
      try {
        (void)cellfield::io::frame_from_labels(img, {}, k, path);
      } catch (const cellfield::InputError&) {
      }
    }
  } catch (const cellfield::Error&) {
  }
  std::remove(path.c_str());
  return 0;
}
