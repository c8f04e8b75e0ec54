#include "halo.hpp"

#include <cstring>

#include "cellfield/io/error.hpp"

namespace cellfield::solver {

namespace {

// A rectangle [x0, x0 + w) x [y0, y0 + h) of window-local points.
struct Rect {
  int x0, y0, w, h;
};

// Appends the rectangle of every channel to `out` (after a poison flag).
void pack(SumFields& s, const Rect& r, std::vector<char>& out) {
  const int W = s.window().w, nc = s.n_channels();
  out.resize(sizeof(std::int64_t) * (1 + std::size_t(nc) * r.w * r.h));
  std::int64_t* o = reinterpret_cast<std::int64_t*>(out.data());
  *o++ = s.poisoned() ? 1 : 0;
  for (int c = 0; c < nc; ++c) {
    const std::int64_t* d = s.raw(c).data();
    for (int y = 0; y < r.h; ++y) {
      std::memcpy(o, d + std::size_t(r.y0 + y) * W + r.x0, sizeof(std::int64_t) * r.w);
      o += r.w;
    }
  }
}

// Adds (or copies) a message into the rectangle.
void unpack(SumFields& s, const Rect& r, const std::vector<char>& in, bool add) {
  const int W = s.window().w, nc = s.n_channels();
  if (in.size() != sizeof(std::int64_t) * (1 + std::size_t(nc) * r.w * r.h))
    throw Error("internal: halo message of the wrong size", ExitCode::internal);
  const std::int64_t* v = reinterpret_cast<const std::int64_t*>(in.data());
  if (*v++) s.set_poisoned(true);
  for (int c = 0; c < nc; ++c) {
    std::int64_t* d = s.raw(c).data();
    for (int y = 0; y < r.h; ++y) {
      std::int64_t* row = d + std::size_t(r.y0 + y) * W + r.x0;
      if (add)
        for (int x = 0; x < r.w; ++x) row[x] += v[x];
      else
        std::memcpy(row, v, sizeof(std::int64_t) * r.w);
      v += r.w;
    }
  }
}

// One exchange phase along one direction: send `lo` to the lower neighbour and
// `hi` to the upper one; what comes from the upper neighbour goes into `from_hi`
// and what comes from the lower one into `from_lo`.
void phase(const Comm& comm, SumFields& s, int lower, int upper, int tag, const Rect& lo, const Rect& hi,
           const Rect& from_hi, const Rect& from_lo, bool add) {
  std::vector<Message> out(2), in(2);
  out[0].peer = lower, out[0].tag = tag, pack(s, lo, out[0].bytes);
  out[1].peer = upper, out[1].tag = tag + 1, pack(s, hi, out[1].bytes);
  in[0].peer = upper, in[0].tag = tag;
  in[1].peer = lower, in[1].tag = tag + 1;
  comm.exchange(out, in);
  unpack(s, from_hi, in[0].bytes, add);
  unpack(s, from_lo, in[1].bytes, add);
}

}  // namespace

std::function<void(SumFields&)> make_halo_exchange(std::shared_ptr<const Comm> comm, const Decomposition& d) {
  return [comm, d](SumFields& s) {
    const int r = comm->rank(), H = d.halo();
    const auto nb = d.neighbours(r);  // left, right, down, up
    const auto b = d.block(r);
    const int bw = b[1] - b[0], bh = b[3] - b[2];
    const Window& w = s.window();
    const bool sx = d.px() > 1, sy = d.py() > 1;
    // Interior columns and rows of the window.
    const int ix0 = sx ? H : 0, iw = sx ? bw : w.w, iy0 = sy ? H : 0, ih = sy ? bh : w.h;
    // Fold: halos into the neighbours' blocks.
    if (sx)
      phase(*comm, s, nb[0], nb[1], 100, {0, 0, H, w.h}, {H + bw, 0, H, w.h}, {bw, 0, H, w.h}, {H, 0, H, w.h}, true);
    if (sy)
      phase(*comm, s, nb[2], nb[3], 110, {ix0, 0, iw, H}, {ix0, H + bh, iw, H}, {ix0, bh, iw, H}, {ix0, H, iw, H},
            true);
    // Fill: the blocks' edges into the neighbours' halos.
    if (sy)
      phase(*comm, s, nb[2], nb[3], 120, {ix0, H, iw, H}, {ix0, bh, iw, H}, {ix0, H + bh, iw, H}, {ix0, 0, iw, H},
            false);
    if (sx)
      phase(*comm, s, nb[0], nb[1], 130, {H, 0, H, w.h}, {bw, 0, H, w.h}, {H + bw, 0, H, w.h}, {0, 0, H, w.h}, false);
    (void)iy0;
    (void)ih;
  };
}

}  // namespace cellfield::solver
