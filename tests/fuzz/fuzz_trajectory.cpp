// libFuzzer target: the trajectory reader (and the checkpoint reader) on HDF5
// bytes written to a temporary file. Any exception other than
// cellfield::Error, and any sanitizer report in cellfield code, is a finding.
// libhdf5 itself is not instrumented; crashes inside it are reported upstream
// (docs/fuzzing.md).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/trajectory.hpp"
#include "fuzz_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/cellfield-fuzz-traj-" + std::to_string(::getpid()) + ".h5";
  if (!cellfield_fuzz::write_file(path, data, size)) return 0;
  try {
    (void)cellfield::io::is_cellfield_trajectory(path);
    cellfield::io::TrajectoryReader r(path);
    const int n = std::min(r.n_frames(), 3);
    for (int k = 0; k < n; ++k) (void)r.read(k);
  } catch (const cellfield::Error&) {
  }
  try {
    (void)cellfield::io::read_checkpoint(path);
  } catch (const cellfield::Error&) {
  }
  std::remove(path.c_str());
  return 0;
}
