// NumPy .npy label arrays: header parsing and frame reading (see npy.hpp).
#include "npy.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <regex>

#include "cellfield/io/error.hpp"
#include "cellfield/io/integer_types.hpp"

namespace cellfield::io::npy {

namespace {

std::string cellpose_hint(const std::string& path) {
  return fmt::format(
      "'{}' is a pickled NumPy object array, not a label array "
      "(a Cellpose _seg.npy is a pickled "
      "dictionary), and cellfield does not unpickle files. "
      "Export its masks as a label array: in "
      "Python, np.save('masks.npy', np.load('{}', "
      "allow_pickle=True).item()['masks']); or save "
      "them from Cellpose as a TIFF (cellpose --save_tif, or "
      "cellpose.io.save_masks)",
      path, path);
}

bool host_big_endian() {
  const std::uint16_t one = 1;
  unsigned char b[2];
  std::memcpy(b, &one, 2);
  return b[0] == 0;
}

}  // namespace

Header read_header(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(fmt::format("cannot open NumPy file '{}'", path));
  char magic[8];
  if (!f.read(magic, 8) || std::memcmp(magic, "\x93NUMPY", 6) != 0)
    throw InputError(fmt::format("'{}' is not a NumPy .npy file (no \\x93NUMPY magic)", path));
  const int major = static_cast<unsigned char>(magic[6]);
  std::uint32_t hlen = 0;
  std::int64_t offset = 0;
  if (major == 1) {
    unsigned char b[2];
    if (!f.read(reinterpret_cast<char*>(b), 2)) throw InputError(fmt::format("'{}': truncated .npy header", path));
    hlen = std::uint32_t(b[0]) | (std::uint32_t(b[1]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    unsigned char b[4];
    if (!f.read(reinterpret_cast<char*>(b), 4)) throw InputError(fmt::format("'{}': truncated .npy header", path));
    hlen = std::uint32_t(b[0]) | (std::uint32_t(b[1]) << 8) | (std::uint32_t(b[2]) << 16) | (std::uint32_t(b[3]) << 24);
    offset = 12;
  } else {
    throw InputError(fmt::format("'{}': .npy format version {} is not supported (1 to 3 are)", path, major));
  }
  if (hlen > (1u << 20)) throw InputError(fmt::format("'{}': .npy header of {} bytes (damaged file?)", path, hlen));
  std::string text(hlen, '\0');
  if (!f.read(text.data(), std::streamsize(hlen))) throw InputError(fmt::format("'{}': truncated .npy header", path));
  Header h;
  h.data_offset = offset + hlen;

  std::smatch m;
  static const std::regex descr_re(R"('descr'\s*:\s*'([<>|=])([a-zA-Z])(\d*)')");
  static const std::regex fortran_re(R"('fortran_order'\s*:\s*(True|False))");
  static const std::regex shape_re(R"('shape'\s*:\s*\(([^)]*)\))");
  if (!std::regex_search(text, m, descr_re)) {
    if (text.find("'descr'") != std::string::npos && text.find("[(") != std::string::npos)
      throw InputError(fmt::format("'{}': a structured NumPy array (record fields) is not a label array", path));
    throw InputError(fmt::format("'{}': .npy header without a readable 'descr' ({})", path, text));
  }
  const char order = m[1].str()[0];
  h.kind = m[2].str()[0];
  if (h.kind == 'O') throw InputError(cellpose_hint(path));
  h.itemsize = m[3].str().empty() ? 0 : std::stoi(m[3].str());
  h.big_endian = order == '>' || (order == '=' && host_big_endian());
  const bool ok_type = (h.kind == 'u' || h.kind == 'i')
                           ? (h.itemsize == 1 || h.itemsize == 2 || h.itemsize == 4 || h.itemsize == 8)
                       : h.kind == 'f' ? (h.itemsize == 4 || h.itemsize == 8)
                       : h.kind == 'b' ? h.itemsize == 1
                                       : false;
  if (!ok_type)
    throw InputError(
        fmt::format("'{}': NumPy dtype '{}{}' is not a label type (expected integers, "
                    "bool, float32 or float64)",
                    path, h.kind, h.itemsize));
  if (!std::regex_search(text, m, fortran_re))
    throw InputError(fmt::format("'{}': .npy header without 'fortran_order' ({})", path, text));
  h.fortran = m[1] == "True";
  if (!std::regex_search(text, m, shape_re))
    throw InputError(fmt::format("'{}': .npy header without a readable 'shape' ({})", path, text));
  const std::string dims = m[1];
  static const std::regex num_re(R"(\d+)");
  for (auto it = std::sregex_iterator(dims.begin(), dims.end(), num_re); it != std::sregex_iterator(); ++it) {
    const std::string d = it->str();
    if (d.size() > 12) throw InputError(fmt::format("'{}': dimension {} is too large", path, d));
    h.shape.push_back(std::stoll(d));
  }
  if (h.shape.size() != 2 && h.shape.size() != 3)
    throw InputError(
        fmt::format("'{}': NumPy array has {} dimensions; expected 2 (one "
                    "image: row, column) or 3 (frame, "
                    "row, column)",
                    path, h.shape.size()));
  // The data must be in the file (overflow-safe: each dimension below 2^40).
  long double bytes = h.itemsize;
  for (std::int64_t d : h.shape) bytes *= (long double)d;
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || (long double)(size) < (long double)(h.data_offset) + bytes)
    throw InputError(fmt::format("'{}': the file holds fewer bytes than its shape needs (truncated?)", path));
  return h;
}

namespace {

// A T from the first sizeof(T) bytes of b (host byte order).
template <class T>
double load(const unsigned char* b) {
  T t;
  std::memcpy(&t, b, sizeof t);
  return double(t);
}

// An integer of `isz` bytes (1, 2, 4 or 8: read_header accepts no other).
template <bool Signed>
double integer(const unsigned char* b, std::size_t isz) {
  return with_integer_type<Signed>(isz, [b](auto t) { return load<decltype(t)>(b); });
}

// Decodes frame k into `dst` (nx * ny values); `store(value, where)` converts.
template <class P, class Store>
void decode_frame(const std::string& path, const Header& h, int k, std::vector<P>& dst, Store store) {
  const bool stack = h.shape.size() == 3;
  const std::int64_t nt = stack ? h.shape[0] : 1, ny = h.shape[stack ? 1 : 0], nx = h.shape[stack ? 2 : 1];
  const std::string where = stack ? fmt::format("'{}' frame {}", path, k) : fmt::format("'{}'", path);
  dst.resize(std::size_t(nx * ny));
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(fmt::format("cannot open NumPy file '{}'", path));
  const std::size_t isz = std::size_t(h.itemsize), n = std::size_t(nx * ny);
  std::vector<unsigned char> buf;
  // C order: frame k is one contiguous block. Fortran order (column-major,
  // first index fastest): element (t, y, x) sits at t + nt (y + ny x).
  auto read_at = [&](std::int64_t element, unsigned char* out, std::size_t count) {
    f.seekg(std::streamoff(h.data_offset + element * std::int64_t(isz)));
    if (!f.read(reinterpret_cast<char*>(out), std::streamsize(count * isz)))
      throw InputError(fmt::format("{}: cannot read array data (truncated?)", where));
  };
  if (!h.fortran) {
    buf.resize(n * isz);
    read_at(std::int64_t(k) * nx * ny, buf.data(), n);
  } else {
    // One column x of every frame at a time (nt * ny elements), not the
    // whole movie.
    std::vector<unsigned char> col(std::size_t(nt * ny) * isz);
    buf.resize(n * isz);
    for (std::int64_t x = 0; x < nx; ++x) {
      read_at(nt * ny * x, col.data(), std::size_t(nt * ny));
      for (std::int64_t y = 0; y < ny; ++y)
        std::memcpy(&buf[std::size_t(y * nx + x) * isz], &col[std::size_t(k + nt * y) * isz], isz);
    }
  }
  const bool swap = h.big_endian != host_big_endian();
  for (std::size_t i = 0; i < n; ++i) {
    unsigned char b[8];
    std::memcpy(b, &buf[i * isz], isz);
    if (swap) std::reverse(b, b + isz);
    double v = 0;
    switch (h.kind) {
      case 'b':
      case 'u':
        v = integer<false>(b, isz);
        break;
      case 'i':
        v = integer<true>(b, isz);
        break;
      case 'f':
        if (isz == 4) v = load<float>(b);
        if (isz == 8) v = load<double>(b);
        break;
    }
    dst[i] = store(v, where);
  }
}

}  // namespace

LabelImage read_frame(const std::string& path, const Header& h, int k) {
  const bool stack = h.shape.size() == 3;
  LabelImage img;
  img.ny = int(h.shape[stack ? 1 : 0]);
  img.nx = int(h.shape[stack ? 2 : 1]);
  decode_frame(path, h, k, img.labels, [](double v, const std::string& where) { return detail::to_label(v, where); });
  return img;
}

GreyImage read_frame_values(const std::string& path, const Header& h, int k) {
  const bool stack = h.shape.size() == 3;
  GreyImage img;
  img.ny = int(h.shape[stack ? 1 : 0]);
  img.nx = int(h.shape[stack ? 2 : 1]);
  decode_frame(path, h, k, img.values, [](double v, const std::string&) { return v; });
  return img;
}

}  // namespace cellfield::io::npy
