// libFuzzer target: HDF5 label datasets (`file.h5:/labels`, 2-D image or 3-D
// time series of any integer or float type). The bytes go to a temporary .h5
// file, read as `FILE:/labels` (and once as plain `FILE`, which must be
// refused as "HDF5 but not a trajectory"). Any exception other than
// cellfield::Error, and any sanitizer report in cellfield code, is a finding.
// libhdf5 is not instrumented (docs/fuzzing.md).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "label_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/cellfield-fuzz-h5label-" + std::to_string(::getpid()) + ".h5";
  if (!cellfield_fuzz::write_file(path, data, size)) return 0;
  cellfield_fuzz::exercise_label_input(path + ":/labels");
  cellfield_fuzz::exercise_label_input(path);
  std::remove(path.c_str());
  return 0;
}
