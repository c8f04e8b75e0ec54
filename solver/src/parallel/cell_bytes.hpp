#pragma once
// A cell's whole state as bytes, for moving it to another process
// (Simulation::migrate): id, patch placement, phi and its history, the model
// fields and theirs, and the per-cell numbers. Both ends run the same binary,
// so the bytes are the values' own representation.
#include <cstring>
#include <vector>

#include "cellfield/io/error.hpp"
#include "cellfield/solver/cell_state.hpp"

namespace cellfield::solver {

namespace bytes {
template <class T>
void put(std::vector<char>& out, const T& v) {
  const char* p = reinterpret_cast<const char*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}
inline void put_field(std::vector<char>& out, const Field& f) {
  put(out, std::int64_t(f.size()));
  const char* p = reinterpret_cast<const char*>(f.data());
  out.insert(out.end(), p, p + sizeof(double) * f.size());
}
template <class T>
T get(const std::vector<char>& in, std::size_t& pos) {
  if (pos + sizeof(T) > in.size()) throw Error("internal: truncated cell message", ExitCode::internal);
  T v;
  std::memcpy(&v, in.data() + pos, sizeof(T));
  pos += sizeof(T);
  return v;
}
inline Field get_field(const std::vector<char>& in, std::size_t& pos) {
  const auto n = get<std::int64_t>(in, pos);
  if (n < 0 || pos + sizeof(double) * std::size_t(n) > in.size())
    throw Error("internal: truncated cell message", ExitCode::internal);
  Field f(n);
  std::memcpy(f.data(), in.data() + pos, sizeof(double) * std::size_t(n));
  pos += sizeof(double) * std::size_t(n);
  return f;
}
}  // namespace bytes

inline void append_cell_bytes(const CellState& c, std::vector<char>& out) {
  using namespace bytes;
  put(out, std::int32_t(c.id));
  put(out, std::int32_t(c.patch.size()));
  put(out, std::int32_t(c.patch.placement().ox));
  put(out, std::int32_t(c.patch.placement().oy));
  put_field(out, c.patch.phi);
  put(out, std::int32_t(c.fields.size()));
  for (const auto& f : c.fields) put_field(out, f);
  for (double v : {c.theta, c.com[0], c.com[1], c.velocity[0], c.velocity[1], c.polarity[0], c.polarity[1], c.area0,
                   c.image_field[0], c.image_field[1]})
    put(out, v);
  put_field(out, c.phi_prev);
  put_field(out, c.phi_prev2);
  put(out, std::int32_t(c.fields_prev.size()));
  for (const auto& f : c.fields_prev) put_field(out, f);
}

inline CellState read_cell_bytes(const std::vector<char>& in, std::size_t& pos) {
  using namespace bytes;
  CellState c;
  c.id = get<std::int32_t>(in, pos);
  const int L = get<std::int32_t>(in, pos);
  const int ox = get<std::int32_t>(in, pos), oy = get<std::int32_t>(in, pos);
  c.patch = CellPatch(L, ox, oy);
  c.patch.phi = get_field(in, pos);
  c.fields.resize(std::size_t(get<std::int32_t>(in, pos)));
  for (auto& f : c.fields) f = get_field(in, pos);
  double* dst[] = {&c.theta,       &c.com[0],      &c.com[1],      &c.velocity[0],
                   &c.velocity[1], &c.polarity[0], &c.polarity[1], &c.area0,
                   &c.image_field[0], &c.image_field[1]};
  for (double* d : dst) *d = get<double>(in, pos);
  c.phi_prev = get_field(in, pos);
  c.phi_prev2 = get_field(in, pos);
  c.fields_prev.resize(std::size_t(get<std::int32_t>(in, pos)));
  for (auto& f : c.fields_prev) f = get_field(in, pos);
  return c;
}

}  // namespace cellfield::solver
