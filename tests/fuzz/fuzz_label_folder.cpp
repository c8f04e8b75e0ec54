// libFuzzer target: a folder of numbered label images. The input is split at
// the separator kSeparator into at most three images, written into a temporary
// folder as t1, t2, t10 (natural order, so t10 comes last), each named .png
// when it starts with the PNG signature and .tif otherwise; the folder is then
// read as one stack. Covers the per-file header checks, frames of different
// sizes, multi-page files in a folder and the per-frame reads. Any exception
// other than cellfield::Error, and any sanitizer report, is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>

#include "label_common.hpp"

namespace {
// Separates the images in one input (seeds: tests/fuzz/corpus/label_folder/).
constexpr std::string_view kSeparator = "\n--next image--\n";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fs = std::filesystem;
  static const fs::path dir = "/tmp/cellfield-fuzz-folder-" + std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(dir, ec);
  if (!fs::create_directories(dir, ec)) return 0;
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  static const char* const names[] = {"t1", "t2", "t10"};
  std::size_t begin = 0;
  for (int k = 0; k < 3 && begin <= in.size(); ++k) {
    std::size_t end = k < 2 ? in.find(kSeparator, begin) : std::string_view::npos;
    if (end == std::string_view::npos) end = in.size();
    const std::string_view part = in.substr(begin, end - begin);
    const bool png = cellfield_fuzz::is_png(part.data(), part.size());
    const fs::path file = dir / (std::string(names[k]) + (png ? ".png" : ".tif"));
    (void)cellfield_fuzz::write_file(file.string(), part.data(), part.size());
    if (end == in.size()) break;
    begin = end + kSeparator.size();
  }
  cellfield_fuzz::exercise_label_input(dir.string());
  fs::remove_all(dir, ec);
  return 0;
}
