// Label images and skeletons -> Frames.
#include "cellfield/io/label_image.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <map>

#include "cellfield/io/error.hpp"
#include "cellfield/io/flood_fill.hpp"

namespace cellfield::io {

bool looks_like_skeleton(const LabelImage& image) {
  std::uint32_t other = 0;
  std::size_t n_on = 0;
  for (std::uint32_t v : image.labels) {
    if (v == 0) continue;
    if (other == 0) other = v;
    if (v != other) return false;  // more than two values: a label image
    ++n_on;
  }
  if (n_on == 0) return false;
  // Thin lines: few "on" pixels have all four neighbours on. A filled mask of
  // one cell has almost all of them interior.
  std::size_t interior = 0;
  for (int y = 1; y + 1 < image.ny; ++y)
    for (int x = 1; x + 1 < image.nx; ++x)
      if (image.at(x, y) && image.at(x - 1, y) && image.at(x + 1, y) && image.at(x, y - 1) && image.at(x, y + 1))
        ++interior;
  if (interior * 5 > n_on) return false;
  // ... and they enclose at least two regions.
  const LabelImage comps = skeleton_to_labels(image);
  const auto n = *std::max_element(comps.labels.begin(), comps.labels.end());
  return n >= 2;
}

LabelImage skeleton_to_labels(const LabelImage& skeleton) {
  LabelImage out;
  out.nx = skeleton.nx;
  out.ny = skeleton.ny;
  out.labels.assign(skeleton.labels.size(), 0);
  std::uint32_t next = 0;
  std::vector<std::pair<int, int>> stack;
  // A zero pixel not yet in a region: it joins region `next`.
  auto take = [&](int x, int y) {
    const std::size_t j = std::size_t(y) * skeleton.nx + x;
    if (skeleton.labels[j] != 0 || out.labels[j] != 0) return false;
    out.labels[j] = next;
    return true;
  };
  for (int y0 = 0; y0 < skeleton.ny; ++y0) {
    for (int x0 = 0; x0 < skeleton.nx; ++x0) {
      const std::size_t i0 = std::size_t(y0) * skeleton.nx + x0;
      if (skeleton.labels[i0] != 0 || out.labels[i0] != 0) continue;
      ++next;
      take(x0, y0);
      // 4-connected flood fill: a 1-pixel 8-connected membrane separates regions.
      flood_fill4(skeleton.nx, skeleton.ny, x0, y0, take, stack);
    }
  }
  return out;
}

Frame frame_from_labels(const LabelImage& image, const ImageOptions& opts, int index, const std::string& source) {
  struct Box {
    int x0, y0, x1, y1;
  };
  std::map<std::uint32_t, Box> boxes;  // ordered: cells come out sorted by label
  for (int y = 0; y < image.ny; ++y) {
    // Labels come in runs along a row: look each run up once.
    int x = 0;
    while (x < image.nx) {
      const std::uint32_t l = image.at(x, y);
      int end = x + 1;
      while (end < image.nx && image.at(end, y) == l) ++end;
      if (l != 0) {
        auto [it, fresh] = boxes.try_emplace(l, Box{x, y, end - 1, y});
        if (!fresh) {
          Box& b = it->second;
          b.x0 = std::min(b.x0, x);
          b.x1 = std::max(b.x1, end - 1);
          b.y0 = std::min(b.y0, y);
          b.y1 = std::max(b.y1, y);
        }
      }
      x = end;
    }
  }
  if (boxes.empty()) throw InputError(fmt::format("'{}' frame {}: no cells (every pixel is 0)", source, index));
  if (boxes.size() == 1)
    throw InputError(
        fmt::format("'{}' frame {}: a single label ({}); a label image needs at least two cells (if this is "
                    "a membrane skeleton, pass --skeleton)",
                    source, index, boxes.begin()->first));
  // CellRecord::label is an int: a label of 2^31 or more would come out negative.
  if (const auto last = boxes.rbegin()->first; last > std::uint32_t(std::numeric_limits<int>::max()))
    throw InputError(
        fmt::format("'{}' frame {}: label {} is above the largest supported label {}; renumber the "
                    "labels (they need not be contiguous)",
                    source, index, last, std::numeric_limits<int>::max()));
  if (!(opts.pixel_size > 0) || !(opts.frame_interval > 0))
    throw Error(fmt::format("pixel size and frame interval must be positive (got {} and {})", opts.pixel_size,
                            opts.frame_interval));

  Frame f;
  f.grid.nx = image.nx;
  f.grid.ny = image.ny;
  f.grid.h = opts.pixel_size;
  f.grid.periodic = false;
  f.time = index * opts.frame_interval;
  f.step = index;
  f.index = index;
  f.source = source;
  f.cells.reserve(boxes.size());
  constexpr int m = kLabelPatchMargin;
  for (const auto& [label, b] : boxes) {
    CellRecord c;
    c.label = int(label);
    c.patch.ox = b.x0 - m;
    c.patch.oy = b.y0 - m;
    c.patch.w = b.x1 - b.x0 + 1 + 2 * m;
    c.patch.h = b.y1 - b.y0 + 1 + 2 * m;
    c.phi.assign(std::size_t(c.patch.w) * c.patch.h, -1.0f);
    for (int y = b.y0; y <= b.y1; ++y)
      for (int x = b.x0; x <= b.x1; ++x)
        if (image.at(x, y) == label) c.phi[std::size_t(y - c.patch.oy) * c.patch.w + (x - c.patch.ox)] = 1.0f;
    f.cells.push_back(std::move(c));
  }
  return f;
}

}  // namespace cellfield::io
