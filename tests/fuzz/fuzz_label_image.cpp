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
  const std::string path = base + (cellfield_fuzz::is_png(data, size) ? ".png" : ".tif");
  if (!cellfield_fuzz::write_file(path, data, size)) return 0;
  cellfield_fuzz::exercise_label_input(path);
  std::remove(path.c_str());
  return 0;
}
