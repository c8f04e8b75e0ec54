#pragma once
// The fuzz targets hand their bytes to the readers as files (the readers take
// paths): writing them, and telling PNG bytes from the rest by the signature.
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <string>

namespace cellfield_fuzz {

// Writes `size` bytes to `path`; false when the file cannot be opened.
inline bool write_file(const std::string& path, const void* data, std::size_t size) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  return true;
}

// Whether the bytes start with the PNG signature (then they go to a .png file,
// others to a .tif).
inline bool is_png(const void* data, std::size_t size) {
  return size >= 8 && std::memcmp(data, "\x89PNG\r\n\x1a\n", 8) == 0;
}

}  // namespace cellfield_fuzz
