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

#include "label_common.hpp"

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
  cellfield_fuzz::exercise_label_input(path);
  std::remove(path.c_str());
  return 0;
}
