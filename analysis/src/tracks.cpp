#include "cellfield/analysis/tracks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <tuple>

#include "cellfield/io/error.hpp"

namespace cellfield::analysis {

namespace {

// Cell index per grid point (inside = phi > 0; the first cell wins an overlap).
std::vector<int> owner_map(const io::Frame& f, std::vector<long>* area) {
  const io::Grid& g = f.grid;
  std::vector<int> owner(std::size_t(g.size()), -1);
  area->assign(f.cells.size(), 0);
  for (std::size_t c = 0; c < f.cells.size(); ++c) {
    const auto& cell = f.cells[c];
    for (int b = 0; b < cell.patch.h; ++b)
      for (int a = 0; a < cell.patch.w; ++a) {
        if (!(cell.at(a, b) > 0) || !cell.patch.inside(a, b, g)) continue;
        const std::size_t i = cell.patch.global_index(a, b, g);
        ++(*area)[c];
        if (owner[i] < 0) owner[i] = int(c);
      }
  }
  return owner;
}

}  // namespace

std::vector<int> match_by_overlap(const io::Frame& prev, const io::Frame& next, double min_fraction) {
  if (prev.grid.nx != next.grid.nx || prev.grid.ny != next.grid.ny)
    throw InputError(fmt::format("'{}': frames {} and {} have different sizes", next.source, prev.index, next.index));
  std::vector<long> area_p, area_n;
  const std::vector<int> op = owner_map(prev, &area_p), on = owner_map(next, &area_n);
  std::map<std::pair<int, int>, long> overlap;
  for (std::size_t i = 0; i < op.size(); ++i)
    if (op[i] >= 0 && on[i] >= 0) ++overlap[{op[i], on[i]}];
  std::vector<std::tuple<long, int, int>> pairs;  // (-overlap, prev, next): sorted = deterministic
  for (const auto& [pn, ov] : overlap) pairs.emplace_back(-ov, pn.first, pn.second);
  std::sort(pairs.begin(), pairs.end());
  std::vector<int> match(next.cells.size(), -1);
  std::vector<char> used(prev.cells.size(), 0);
  for (const auto& [negov, p, n] : pairs) {
    if (used[std::size_t(p)] || match[std::size_t(n)] >= 0) continue;
    const double smaller = double(std::min(area_p[std::size_t(p)], area_n[std::size_t(n)]));
    if (double(-negov) < min_fraction * smaller) continue;
    used[std::size_t(p)] = 1;
    match[std::size_t(n)] = p;
  }
  return match;
}

CellTracker::Step CellTracker::add(const io::Frame& frame, const std::vector<CellShape>& shapes) {
  const std::size_t n = frame.cells.size();
  Step s;
  s.track.assign(n, -1);
  s.velocity.assign(n, {io::kNaN, io::kNaN});
  s.unwrapped.resize(n);
  if (keep_identities_) {
    for (std::size_t i = 0; i < n; ++i) s.track[i] = frame.cells[i].label;
  } else if (frames_ > 0) {
    const std::vector<int> m = match_by_overlap(prev_frame_, frame);
    for (std::size_t i = 0; i < n; ++i)
      if (m[i] >= 0) s.track[i] = prev_track_[std::size_t(m[i])];
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (s.track[i] < 0) s.track[i] = next_track_++;
    next_track_ = std::max(next_track_, s.track[i] + 1);
    const Vec2 com = shapes[i].geometry.com;
    auto it = tracks_.find(s.track[i]);
    if (it != tracks_.end() && !it->second.empty() && it->second.back().frame == frames_ - 1) {
      const Point& last = it->second.back();
      // Continue from the previous unwrapped position by a minimum-image step.
      Vec2 last_wrapped = last.r;
      if (frame.grid.periodic) {
        last_wrapped[0] -= frame.grid.lx() * std::floor(last_wrapped[0] / frame.grid.lx());
        last_wrapped[1] -= frame.grid.ly() * std::floor(last_wrapped[1] / frame.grid.ly());
      }
      const Vec2 d = displacement(last_wrapped, com, frame.grid);
      s.unwrapped[i] = {last.r[0] + d[0], last.r[1] + d[1]};
      const double dt = frame.time - last.time;
      if (dt > 0) s.velocity[i] = {d[0] / dt, d[1] / dt};
    } else {
      s.unwrapped[i] = com;
    }
    tracks_[s.track[i]].push_back({frames_, frame.time, s.unwrapped[i]});
  }
  if (!keep_identities_) prev_frame_ = frame;
  prev_track_ = s.track;
  prev_time_ = frame.time;
  ++frames_;
  return s;
}

std::vector<CellTracker::MsdRow> CellTracker::msd() const {
  std::map<int, MsdRow> rows;
  for (const auto& [id, pts] : tracks_) {
    for (std::size_t a = 0; a < pts.size(); ++a)
      for (std::size_t b = a + 1; b < pts.size(); ++b) {
        // A track is contiguous in frames (a missed match starts a new track).
        const int lag = pts[b].frame - pts[a].frame;
        MsdRow& r = rows[lag];
        r.lag = lag;
        const double dx = pts[b].r[0] - pts[a].r[0], dy = pts[b].r[1] - pts[a].r[1];
        r.msd += dx * dx + dy * dy;
        r.time += pts[b].time - pts[a].time;
        ++r.n;
      }
  }
  std::vector<MsdRow> out;
  for (auto& [lag, r] : rows) {
    r.msd /= double(r.n);
    r.time /= double(r.n);
    out.push_back(r);
  }
  return out;
}

}  // namespace cellfield::analysis
