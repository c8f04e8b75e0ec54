#include "cellfield/analysis/defect_tracks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "cellfield/io/error.hpp"

namespace cellfield::analysis {

std::vector<int> linear_assignment(const std::vector<double>& a, int n, int m) {
  // Shortest augmenting paths with potentials (Kuhn-Munkres, the classic
  // O(n^2 m) formulation), 1-based internally.
  if (n > m) throw Error("linear_assignment: more rows than columns", ExitCode::internal);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(std::size_t(n) + 1, 0), v(std::size_t(m) + 1, 0);
  std::vector<int> p(std::size_t(m) + 1, 0), way(std::size_t(m) + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(std::size_t(m) + 1, inf);
    std::vector<char> used(std::size_t(m) + 1, 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j)
        if (!used[j]) {
          const double cur = a[std::size_t(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
          if (cur < minv[j]) minv[j] = cur, way[j] = j0;
          if (minv[j] < delta) delta = minv[j], j1 = j;
        }
      for (int j = 0; j <= m; ++j)
        if (used[j])
          u[p[j]] += delta, v[j] -= delta;
        else
          minv[j] -= delta;
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0);
  }
  std::vector<int> row_to_col(std::size_t(n), -1);
  for (int j = 1; j <= m; ++j)
    if (p[j]) row_to_col[std::size_t(p[j] - 1)] = j - 1;
  return row_to_col;
}

int DefectTracking::n_creations() const {
  return int(std::count_if(events.begin(), events.end(),
                           [](const DefectEvent& e) { return e.kind == DefectEvent::Kind::creation; }));
}
int DefectTracking::n_annihilations() const { return int(events.size()) - n_creations(); }

namespace {

double dist2(const Vec2& a, const Vec2& b, const io::Grid& g) {
  const Vec2 d = displacement(a, b, g);
  return d[0] * d[0] + d[1] * d[1];
}

}  // namespace

DefectTracking track_defects(const std::vector<std::vector<Defect>>& frames, const std::vector<double>& times,
                             const io::Grid& g, const TrackingOptions& o) {
  if (times.size() != frames.size()) throw Error("track_defects: one time per frame expected", ExitCode::internal);
  if (!(o.max_displacement > 0)) throw Error("maximum defect displacement must be positive");
  if (o.memory < 0) throw Error("defect tracking memory must not be negative");
  DefectTracking res;
  const double L2 = o.max_displacement * o.max_displacement;
  const double forbidden = 1e6 * L2 + 1.0;
  std::set<double> charges;
  for (const auto& f : frames)
    for (const Defect& d : f) charges.insert(d.charge);

  for (int k = 0; k < int(frames.size()); ++k)
    for (const Defect& d : frames[std::size_t(k)]) res.defects.push_back({k, times[std::size_t(k)], d, -1});
  // Index of each frame's first detection.
  std::vector<std::size_t> start(frames.size() + 1, 0);
  for (std::size_t k = 0; k < frames.size(); ++k) start[k + 1] = start[k] + frames[k].size();

  for (double q : charges) {
    std::vector<int> active;  // track ids of this charge that may still be continued
    for (int k = 0; k < int(frames.size()); ++k) {
      std::vector<std::size_t> det;
      for (std::size_t i = start[std::size_t(k)]; i < start[std::size_t(k) + 1]; ++i)
        if (res.defects[i].defect.charge == q) det.push_back(i);
      // Forget tracks unseen for more than `memory` frames.
      active.erase(std::remove_if(active.begin(), active.end(),
                                  [&](int t) { return k - res.tracks[std::size_t(t)].last_frame > o.memory + 1; }),
                   active.end());
      const int n = int(active.size()), m = int(det.size());
      std::vector<int> link(std::size_t(m), -1);  // detection -> track
      if (n > 0 && m > 0) {
        // (n + m) x (n + m): tracks + "new" rows, detections + "lost" columns.
        const int N = n + m;
        std::vector<double> c(std::size_t(N) * N, 0.0);
        for (int i = 0; i < N; ++i)
          for (int j = 0; j < N; ++j) {
            double v;
            if (i < n && j < m) {
              const DefectTrack& t = res.tracks[std::size_t(active[std::size_t(i)])];
              const double d2 = dist2(res.defects[t.points.back()].defect.position,
                                      res.defects[det[std::size_t(j)]].defect.position, g);
              v = d2 <= L2 ? d2 : forbidden;
            } else if (i < n || j < m) {
              v = L2;
            } else {
              v = 0;
            }
            c[std::size_t(i) * N + j] = v;
          }
        const std::vector<int> a = linear_assignment(c, N, N);
        for (int i = 0; i < n; ++i) {
          const int j = a[std::size_t(i)];
          if (j < m && c[std::size_t(i) * N + j] < forbidden) link[std::size_t(j)] = active[std::size_t(i)];
        }
      }
      for (int j = 0; j < m; ++j) {
        const std::size_t di = det[std::size_t(j)];
        int t = link[std::size_t(j)];
        if (t < 0) {
          t = int(res.tracks.size());
          DefectTrack nt;
          nt.id = t;
          nt.charge = q;
          nt.first_frame = k;
          res.tracks.push_back(nt);
          active.push_back(t);
        }
        DefectTrack& tr = res.tracks[std::size_t(t)];
        tr.points.push_back(di);
        tr.last_frame = k;
        tr.n_frames++;
        res.defects[di].track = t;
      }
      std::sort(active.begin(), active.end());
    }
  }
  // Track ids in order of first appearance (frame, then position), whatever the
  // order of the charges above.
  {
    std::vector<int> order(res.tracks.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = int(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return res.tracks[std::size_t(a)].points.front() < res.tracks[std::size_t(b)].points.front();
    });
    std::vector<int> new_id(order.size());
    std::vector<DefectTrack> sorted;
    for (std::size_t r = 0; r < order.size(); ++r) {
      new_id[std::size_t(order[r])] = int(r);
      sorted.push_back(res.tracks[std::size_t(order[r])]);
      sorted.back().id = int(r);
    }
    res.tracks.swap(sorted);
    for (TrackedDefect& d : res.defects) d.track = new_id[std::size_t(d.track)];
  }
  // Steps.
  for (const DefectTrack& t : res.tracks)
    for (std::size_t s = 1; s < t.points.size(); ++s) {
      const TrackedDefect& a = res.defects[t.points[s - 1]];
      const TrackedDefect& b = res.defects[t.points[s]];
      const double dt = b.time - a.time;
      if (!(dt > 0)) continue;
      const Vec2 d = displacement(a.defect.position, b.defect.position, g);
      DefectStep st;
      st.track = t.id;
      st.charge = t.charge;
      st.frame = b.frame;
      st.time = b.time;
      st.velocity = {d[0] / dt, d[1] / dt};
      const double dir = std::atan2(st.velocity[1], st.velocity[0]);
      if (t.charge == 0.5) {
        st.motion_angle = wrap_angle(dir - a.defect.axis);
      } else if (t.charge == -0.5) {
        const double third = 2 * M_PI / 3;
        st.motion_angle = std::remainder(dir - a.defect.axis, third);
      } else {
        st.motion_angle = io::kNaN;
      }
      if (d[0] == 0 && d[1] == 0) st.motion_angle = io::kNaN;
      res.steps.push_back(st);
    }
  // Creation and annihilation pairs, greedy by distance within each frame.
  const int last = int(frames.size()) - 1;
  for (int pass = 0; pass < 2; ++pass) {
    const bool creation = pass == 0;
    std::map<int, std::vector<int>> plus, minus;  // frame -> tracks
    for (const DefectTrack& t : res.tracks) {
      const int f = creation ? t.first_frame : t.last_frame;
      if (creation ? f == 0 : f == last) continue;  // already there / still there
      if (t.charge == 0.5) plus[f].push_back(t.id);
      if (t.charge == -0.5) minus[f].push_back(t.id);
    }
    for (const auto& [f, ps] : plus) {
      auto it = minus.find(f);
      if (it == minus.end()) continue;
      struct Cand {
        double d2;
        int p, m;
      };
      std::vector<Cand> cands;
      auto pos = [&](int t) {
        const DefectTrack& tr = res.tracks[std::size_t(t)];
        return res.defects[creation ? tr.points.front() : tr.points.back()].defect.position;
      };
      for (int p : ps)
        for (int m : it->second) {
          const double d2 = dist2(pos(p), pos(m), g);
          if (d2 <= o.pair_distance * o.pair_distance) cands.push_back({d2, p, m});
        }
      std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) {
        return a.d2 != b.d2 ? a.d2 < b.d2 : (a.p != b.p ? a.p < b.p : a.m < b.m);
      });
      std::set<int> used;
      for (const Cand& c : cands) {
        if (used.count(c.p) || used.count(c.m)) continue;
        used.insert(c.p);
        used.insert(c.m);
        DefectEvent e;
        e.kind = creation ? DefectEvent::Kind::creation : DefectEvent::Kind::annihilation;
        e.frame = f;
        e.time = times[std::size_t(f)];
        const Vec2 a = pos(c.p), d = displacement(a, pos(c.m), g);
        Vec2 mid{a[0] + 0.5 * d[0], a[1] + 0.5 * d[1]};
        if (g.periodic) {
          mid[0] -= g.lx() * std::floor(mid[0] / g.lx());
          mid[1] -= g.ly() * std::floor(mid[1] / g.ly());
        }
        e.position = mid;
        e.track_plus = c.p;
        e.track_minus = c.m;
        e.distance = std::sqrt(c.d2);
        res.events.push_back(e);
      }
    }
  }
  std::stable_sort(res.events.begin(), res.events.end(),
                   [](const DefectEvent& a, const DefectEvent& b) { return a.frame < b.frame; });
  return res;
}

}  // namespace cellfield::analysis
