// Tracking of defects moved by a known displacement per frame: speeds, motion
// angles, periodic crossings, memory, creation and annihilation events.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cellfield/analysis/defect_flow.hpp"
#include "cellfield/analysis/defect_tracks.hpp"

using namespace cellfield;
using analysis::Defect;

namespace {
Defect make(double x, double y, double q, double axis = 0) {
  Defect d;
  d.position = {x, y};
  d.charge = q;
  d.axis = axis;
  return d;
}
}  // namespace

TEST(LinearAssignment, MatchesBruteForceOnRandomMatrices) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 10);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 1 + trial % 5, m = n + trial % 3;
    std::vector<double> c(std::size_t(n) * m);
    for (double& v : c) v = u(rng);
    const auto a = analysis::linear_assignment(c, n, m);
    double got = 0;
    for (int i = 0; i < n; ++i) got += c[std::size_t(i) * m + a[std::size_t(i)]];
    // Brute force over injections rows -> columns.
    std::vector<int> cols(static_cast<std::size_t>(m) + 0);
    for (int j = 0; j < m; ++j) cols[std::size_t(j)] = j;
    double best = 1e300;
    do {
      double s = 0;
      for (int i = 0; i < n; ++i) s += c[std::size_t(i) * m + cols[std::size_t(i)]];
      best = std::min(best, s);
    } while (std::next_permutation(cols.begin(), cols.end()));
    EXPECT_NEAR(got, best, 1e-9);
  }
}

TEST(DefectTracks, ConstantVelocitiesAcrossThePeriodicBoundary) {
  const io::Grid g{100, 80, 0.5, true};  // 50 x 40 length units
  const double dt = 0.5;
  const analysis::Vec2 vp{1.2, -0.4}, vm{-0.6, 0.9};  // length / time
  std::vector<std::vector<Defect>> frames;
  std::vector<double> times;
  for (int k = 0; k < 12; ++k) {
    const double t = k * dt;
    auto wrapx = [&](double x) { return x - 50 * std::floor(x / 50); };
    auto wrapy = [&](double y) { return y - 40 * std::floor(y / 40); };
    // The +1/2 crosses x = 50 -> 0, moves along its axis (axis = direction of v).
    const double ap = std::atan2(vp[1], vp[0]);
    frames.push_back({make(wrapx(45 + vp[0] * t), wrapy(20 + vp[1] * t), 0.5, ap),
                      make(wrapx(10 + vm[0] * t), wrapy(35 + vm[1] * t), -0.5, 0.0),
                      make(wrapx(25 + vp[0] * t), wrapy(8 + vp[1] * t), 0.5, ap + M_PI / 2)});
    times.push_back(t);
  }
  analysis::TrackingOptions o;
  o.max_displacement = 2.0;
  const auto tr = analysis::track_defects(frames, times, g, o);
  ASSERT_EQ(tr.tracks.size(), 3u);
  for (const auto& t : tr.tracks) {
    EXPECT_EQ(t.n_frames, 12);
    EXPECT_EQ(t.first_frame, 0);
    EXPECT_EQ(t.last_frame, 11);
  }
  EXPECT_EQ(tr.steps.size(), 33u);
  for (const auto& s : tr.steps) {
    const analysis::Vec2& want = s.charge > 0 ? vp : vm;
    EXPECT_NEAR(s.velocity[0], want[0], 1e-9);
    EXPECT_NEAR(s.velocity[1], want[1], 1e-9);
  }
  // The first +1/2 moves head-first (angle 0), the second sideways (-pi/2).
  for (const auto& s : tr.steps) {
    if (s.charge < 0) continue;
    const auto& first = tr.defects[tr.tracks[std::size_t(s.track)].points.front()];
    const double want = first.defect.position[1] > 15 ? 0.0 : -M_PI / 2;
    EXPECT_NEAR(s.motion_angle, want, 1e-9);
  }
  EXPECT_TRUE(tr.events.empty());
}

TEST(DefectTracks, PairCreatedInFrameKIsOneCreationEvent) {
  const io::Grid g{200, 200, 0.5, false};
  std::vector<std::vector<Defect>> frames;
  std::vector<double> times;
  const int k_create = 4, k_annihilate = 9;
  for (int k = 0; k < 12; ++k) {
    std::vector<Defect> f{make(10 + 0.3 * k, 10, 0.5), make(80, 80 - 0.2 * k, -0.5)};
    if (k >= k_create && k < k_annihilate) {
      // Created at (50, 50), the two separate along x by 0.4 per frame each.
      const double s = 0.4 * (k - k_create) + 0.5;
      f.push_back(make(50 + s, 50, 0.5));
      f.push_back(make(50 - s, 50, -0.5));
    }
    frames.push_back(f);
    times.push_back(k * 2.0);
  }
  // A defect missing for two frames keeps its track (memory 3).
  frames[6].erase(frames[6].begin());
  frames[7].erase(frames[7].begin());
  analysis::TrackingOptions o;
  o.max_displacement = 1.5;
  o.memory = 3;
  o.pair_distance = 2.0;
  const auto tr = analysis::track_defects(frames, times, g, o);
  EXPECT_EQ(tr.tracks.size(), 4u);
  ASSERT_EQ(tr.n_creations(), 1);
  const auto& e = tr.events.front();
  EXPECT_EQ(e.kind, analysis::DefectEvent::Kind::creation);
  EXPECT_EQ(e.frame, k_create);
  EXPECT_NEAR(e.position[0], 50, 1e-9);
  EXPECT_NEAR(e.position[1], 50, 1e-9);
  // The pair, 2.0 + 2 * 0.4 * 4 = 4.2 apart when it disappears, is beyond
  // pair_distance: not an annihilation...
  EXPECT_EQ(tr.n_annihilations(), 0);
  // ...but with a larger pair distance it is one.
  o.pair_distance = 5.0;
  const auto tr2 = analysis::track_defects(frames, times, g, o);
  EXPECT_EQ(tr2.n_creations(), 1);
  ASSERT_EQ(tr2.n_annihilations(), 1);
  EXPECT_EQ(tr2.events.back().frame, k_annihilate - 1);
  // Speeds: 0.15 per time unit for the long +1/2 (also over the gap), 0.2 for
  // the created ones.
  for (const auto& s : tr.steps) {
    const auto& t = tr.tracks[std::size_t(s.track)];
    const double sp = std::hypot(s.velocity[0], s.velocity[1]);
    if (t.first_frame == 0) {
      EXPECT_NEAR(sp, s.charge > 0 ? 0.15 : 0.1, 1e-9);
    } else {
      EXPECT_NEAR(sp, 0.2, 1e-9);
    }
  }
  const auto& long_plus = tr.tracks[0];
  EXPECT_EQ(long_plus.n_frames, 10);
  EXPECT_EQ(long_plus.last_frame, 11);
}

TEST(DefectTracks, ForbiddenLinksStartNewTracks) {
  const io::Grid g{100, 100, 1.0, false};
  std::vector<std::vector<Defect>> frames{{make(10, 10, 0.5)}, {make(20, 10, 0.5)}};
  analysis::TrackingOptions o;
  o.max_displacement = 3;
  const auto tr = analysis::track_defects(frames, {0, 1}, g, o);
  EXPECT_EQ(tr.tracks.size(), 2u);
  EXPECT_TRUE(tr.steps.empty());
  // Charges are never linked with each other.
  frames = {{make(10, 10, 0.5)}, {make(10.5, 10, -0.5)}};
  EXPECT_EQ(analysis::track_defects(frames, {0, 1}, g, o).tracks.size(), 2u);
}

TEST(DefectTracks, PersistentTracksHaveTheirOwnHeadFirstFraction) {
  // One +1/2 seen in 12 frames moving head-first at 0.5 per time unit, and
  // three seen in 3 frames each moving tail-first at 2: 11 head-first and 6
  // tail-first steps in all, the 11 of the long track alone with at least 10
  // detections.
  const io::Grid g{200, 200, 0.5, false};
  std::vector<std::vector<Defect>> frames(12);
  std::vector<double> times;
  for (int k = 0; k < 12; ++k) {
    times.push_back(k);
    frames[std::size_t(k)].push_back(make(10 + 0.5 * k, 50, 0.5, 0.0));
    for (int j = 0; j < 3; ++j)
      if (k >= 3 * j && k < 3 * j + 3)
        frames[std::size_t(k)].push_back(make(40 + 20 * j + 2 * (k - 3 * j), 20, 0.5, 0.0));
  }
  for (auto& f : frames)
    for (auto& d : f)
      if (d.position[1] == 20) d.axis = M_PI;  // moving along +x toward its tail
  analysis::TrackingOptions o;
  o.max_displacement = 3;
  const auto tr = analysis::track_defects(frames, times, g, o);
  ASSERT_EQ(tr.tracks.size(), 4u);
  const auto tt = analysis::tracking_tables(tr, times, 10);
  const auto& s = tt.summary;
  EXPECT_EQ(s["n_steps_plus"].get<long>(), 17);
  EXPECT_NEAR(s["head_first_fraction_plus"].get<double>(), 11.0 / 17, 1e-12);
  EXPECT_NEAR(s["mean_speed_plus"].get<double>(), (11 * 0.5 + 6 * 2.0) / 17, 1e-12);
  EXPECT_EQ(s["persistent_frames"].get<int>(), 10);
  EXPECT_EQ(s["n_steps_plus_persistent"].get<long>(), 11);
  EXPECT_NEAR(s["head_first_fraction_plus_persistent"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(s["mean_speed_plus_persistent"].get<double>(), 0.5, 1e-12);
  // With 3 detections as the bound every track counts.
  const auto all = analysis::tracking_tables(tr, times, 3).summary;
  EXPECT_EQ(all["n_steps_plus_persistent"].get<long>(), 17);
  EXPECT_NEAR(all["head_first_fraction_plus_persistent"].get<double>(), 11.0 / 17, 1e-12);
  // Wilson 95 % interval of 11 / 17 (the closed form evaluated separately in
  // Python): [0.41300, 0.82690]; of 11 / 11: [n / (n + z^2), 1] = [0.74117, 1].
  const auto ci = s["head_first_fraction_plus_ci"];
  EXPECT_NEAR(ci[0].get<double>(), 0.41300, 2e-5);
  EXPECT_NEAR(ci[1].get<double>(), 0.82690, 2e-5);
  const auto cp = s["head_first_fraction_plus_persistent_ci"];
  EXPECT_NEAR(cp[0].get<double>(), 0.74117, 2e-5);
  EXPECT_NEAR(cp[1].get<double>(), 1.0, 1e-12);
}

TEST(WilsonInterval, KnownValuesAndEdges) {
  // 5 of 10 at z = 1.96: 0.5 -+ 0.2634 (the textbook value).
  const auto a = analysis::wilson_interval(5, 10, 1.959963984540054);
  EXPECT_NEAR(a[0], 0.23659, 2e-5);
  EXPECT_NEAR(a[1], 0.76341, 2e-5);
  // 0 of 20: [0, z^2 / (n + z^2)] = [0, 0.16113].
  const auto b = analysis::wilson_interval(0, 20, 1.959963984540054);
  EXPECT_EQ(b[0], 0.0);
  EXPECT_NEAR(b[1], 0.16113, 2e-5);
  EXPECT_TRUE(std::isnan(analysis::wilson_interval(0, 0, 1.96)[0]));
}
