#pragma once
// NumPy `.npy` label arrays (format versions 1-3, docs/input-images.md): the
// header is a short Python dict literal ('descr', 'fortran_order', 'shape')
// followed by the raw array. No library on Debian reads it from C++, and the
// format is a fixed, documented layout, so it is parsed here; pickled object
// arrays (a Cellpose `_seg.npy` is a pickled dictionary) are refused.
#include <cstdint>
#include <string>
#include <vector>

#include "cellfield/io/label_image.hpp"

namespace cellfield::io {
namespace detail {
// Checks that a decoded pixel value is a label (a non-negative integer below
// 2^32; image_readers.cpp) and converts it; `where` names file and frame.
std::uint32_t to_label(double v, const std::string& where);
}  // namespace detail
}  // namespace cellfield::io

namespace cellfield::io::npy {

struct Header {
  char kind = 'u';   // 'u', 'i', 'f' or 'b'
  int itemsize = 1;  // bytes
  bool big_endian = false;
  bool fortran = false;
  std::vector<std::int64_t> shape;  // 2-D (row, column) or 3-D (frame, row, column)
  std::int64_t data_offset = 0;     // bytes from the start of the file
};

// Reads and checks the header: a 2-D or 3-D numeric array whose data fit in
// the file. Throws InputError naming the file otherwise (with how to export
// masks for a pickled object array).
Header read_header(const std::string& path);

// Frame k (0 for a 2-D array) as labels; values are checked like every label
// image.
LabelImage read_frame(const std::string& path, const Header& h, int k);
// Frame k as stored, unchecked.
GreyImage read_frame_values(const std::string& path, const Header& h, int k);

}  // namespace cellfield::io::npy
