#include "output.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>

#include "cell_bytes.hpp"
#include "cellfield/io/error.hpp"

namespace cellfield::solver {

namespace {

using bytes::get;
using bytes::put;

void put_string(std::vector<char>& out, const std::string& s) {
  put(out, std::int64_t(s.size()));
  out.insert(out.end(), s.begin(), s.end());
}
std::string get_string(const std::vector<char>& in, std::size_t& pos) {
  const auto n = get<std::int64_t>(in, pos);
  if (n < 0 || pos + std::size_t(n) > in.size()) throw Error("internal: truncated output message", ExitCode::internal);
  std::string s(in.data() + pos, std::size_t(n));
  pos += std::size_t(n);
  return s;
}
template <class T>
void put_vector(std::vector<char>& out, const std::vector<T>& v) {
  put(out, std::int64_t(v.size()));
  const char* p = reinterpret_cast<const char*>(v.data());
  out.insert(out.end(), p, p + sizeof(T) * v.size());
}
template <class T>
std::vector<T> get_vector(const std::vector<char>& in, std::size_t& pos) {
  const auto n = get<std::int64_t>(in, pos);
  if (n < 0 || pos + sizeof(T) * std::size_t(n) > in.size())
    throw Error("internal: truncated output message", ExitCode::internal);
  std::vector<T> v(static_cast<std::size_t>(n));
  std::memcpy(v.data(), in.data() + pos, sizeof(T) * std::size_t(n));
  pos += sizeof(T) * std::size_t(n);
  return v;
}

void put_record(std::vector<char>& out, const io::CellRecord& r) {
  put(out, std::int32_t(r.label));
  for (int v : {r.patch.ox, r.patch.oy, r.patch.w, r.patch.h}) put(out, std::int32_t(v));
  put_vector(out, r.phi);
  for (double v : {r.com[0], r.com[1], r.velocity[0], r.velocity[1], r.polarity[0], r.polarity[1], r.orientation})
    put(out, v);
  put(out, std::int32_t(r.fields.size()));
  for (const auto& [k, v] : r.fields) put_string(out, k), put_vector(out, v);
  put(out, std::int32_t(r.scalars.size()));
  for (const auto& [k, v] : r.scalars) put_string(out, k), put(out, v);
}

io::CellRecord get_record(const std::vector<char>& in, std::size_t& pos) {
  io::CellRecord r;
  r.label = get<std::int32_t>(in, pos);
  r.patch.ox = get<std::int32_t>(in, pos);
  r.patch.oy = get<std::int32_t>(in, pos);
  r.patch.w = get<std::int32_t>(in, pos);
  r.patch.h = get<std::int32_t>(in, pos);
  r.phi = get_vector<float>(in, pos);
  double* dst[] = {&r.com[0],      &r.com[1],      &r.velocity[0], &r.velocity[1],
                   &r.polarity[0], &r.polarity[1], &r.orientation};
  for (double* d : dst) *d = get<double>(in, pos);
  const int nf = get<std::int32_t>(in, pos);
  for (int q = 0; q < nf; ++q) {
    std::string k = get_string(in, pos);
    r.fields[k] = get_vector<float>(in, pos);
  }
  const int ns = get<std::int32_t>(in, pos);
  for (int q = 0; q < ns; ++q) {
    std::string k = get_string(in, pos);
    r.scalars[k] = get<double>(in, pos);
  }
  return r;
}

// An error as one string ("code\nmessage"), to pass between processes.
std::string encode(const Error& e) { return fmt::format("{}\n{}", int(e.code()), e.what()); }

// Throws the encoded error, marked agreed: every process throws it.
[[noreturn]] void throw_agreed(const std::string& s) {
  const auto nl = s.find('\n');
  mark_agreed();
  throw Error(s.substr(nl + 1), ExitCode(std::stoi(s.substr(0, nl))));
}

// Errors of the writing on process `root`, kept until every process has done
// its part of the collective work, then made everybody's.
class RootErrors {
 public:
  RootErrors(const Comm& c, int root = 0) : comm_(c), root_(root) {}
  void run(const std::function<void()>& fn) {
    if (comm_.rank() != root_ || !err_.empty()) return;
    try {
      fn();
    } catch (const Error& e) {
      err_ = encode(e);
    }
  }
  void finish() {
    if (comm_.size() > 1) comm_.broadcast(err_, root_);
    if (!err_.empty()) throw_agreed(err_);
  }

 private:
  const Comm& comm_;
  int root_;
  std::string err_;
};

}  // namespace

void on_root(const Comm& comm, const std::function<void()>& fn, int root) {
  if (comm.size() == 1) {
    fn();
    return;
  }
  RootErrors errors(comm, root);
  errors.run(fn);
  errors.finish();
}

void on_all(const Comm& comm, const std::function<void()>& fn) {
  if (comm.size() == 1) {
    fn();
    return;
  }
  std::string s;
  try {
    fn();
  } catch (const Error& e) {
    s = encode(e);
  }
  // The lowest process with an error speaks for all.
  long long first = s.empty() ? comm.size() : comm.rank();
  comm.min(&first, 1);
  if (first == comm.size()) return;
  comm.broadcast(s, int(first));
  throw_agreed(s);
}

void write_frame(Simulation& sim, io::TrajectoryWriter* writer, const std::map<std::string, double>& solver_stats,
                 int file_patch) {
  const Comm& comm = sim.comm();
  io::Frame f = sim.frame_header();  // collective: the energies
  f.solver = solver_stats;
  const int n = sim.n_cells();
  RootErrors errors(comm);
  errors.run([&] { writer->begin_frame(f); });
  for (int first = 0; first < n; first += kOutputChunk) {
    const int last = std::min(n, first + kOutputChunk);
    auto mine = sim.frame_cells(first, last);
    std::vector<io::CellRecord> chunk;
    if (comm.size() == 1) {
      chunk = std::move(mine);
    } else {
      std::vector<char> out;
      for (const auto& r : mine) put_record(out, r);
      const auto all = comm.gather(out, 0);
      for (const auto& b : all) {
        std::size_t pos = 0;
        while (pos < b.size()) chunk.push_back(get_record(b, pos));
      }
      std::sort(chunk.begin(), chunk.end(), [](const auto& a, const auto& b) { return a.label < b.label; });
    }
    errors.run([&] {
      if (int(chunk.size()) != last - first)
        throw Error(fmt::format("internal: frame chunk [{}, {}) has {} cells", first, last, chunk.size()),
                    ExitCode::internal);
      // Frame 0 has no previous step: its velocities are unknown (NaN), as the
      // analysis has them (docs/file-format.md).
      if (f.step == 0)
        for (auto& c : chunk) c.velocity = {io::kNaN, io::kNaN};
      for (auto& c : chunk)
        if (c.patch.w < file_patch) c = io::reembed_cell(c, file_patch);
      writer->append_cells(chunk);
    });
  }
  errors.run([&] { writer->end_frame(); });
  errors.finish();
}

namespace {
// The per-cell integer arrays of a checkpoint and their values per cell.
const std::map<std::string, std::size_t> kCheckpointInts{{"offset", 2}, {"patch_side", 1}};
}  // namespace

void write_checkpoint(const Simulation& sim, const std::string& path, long n_frames) {
  const Comm& comm = sim.comm();
  const int n = sim.n_cells();
  const auto sizes = sim.checkpoint_cell_sizes();
  const io::Checkpoint header = sim.checkpoint_header(n_frames);
  RootErrors errors(comm);
  std::unique_ptr<io::CheckpointWriter> out;
  errors.run([&] { out = std::make_unique<io::CheckpointWriter>(path, header, n, sizes, kCheckpointInts); });
  for (int first = 0; first < n; first += kOutputChunk) {
    const int last = std::min(n, first + kOutputChunk);
    std::vector<int> ids;
    io::Checkpoint part = sim.checkpoint_part(first, last, ids);
    if (comm.size() == 1) {
      errors.run([&] { out->append_cells(first, last - first, part.reals, part.ints); });
      continue;
    }
    std::vector<char> bytes;
    put_vector(bytes, ids);
    put(bytes, std::int32_t(part.reals.size()));
    for (const auto& [k, v] : part.reals) put_string(bytes, k), put_vector(bytes, v);
    put(bytes, std::int32_t(part.ints.size()));
    for (const auto& [k, v] : part.ints) put_string(bytes, k), put_vector(bytes, v);
    const auto all = comm.gather(bytes, 0);
    if (comm.rank() != 0) continue;
    // Each process's part, then the chunk's cells in id order.
    struct Part {
      std::vector<int> ids;
      std::map<std::string, std::vector<double>> reals;
      std::map<std::string, std::vector<long long>> ints;
    };
    std::vector<Part> parts(all.size());
    std::vector<std::pair<int, std::pair<int, int>>> order;  // id, (part, index in part)
    for (std::size_t r = 0; r < all.size(); ++r) {
      std::size_t pos = 0;
      auto& p = parts[r];
      p.ids = get_vector<int>(all[r], pos);
      const int nr = get<std::int32_t>(all[r], pos);
      for (int q = 0; q < nr; ++q) {
        std::string k = get_string(all[r], pos);
        p.reals[k] = get_vector<double>(all[r], pos);
      }
      const int ni = get<std::int32_t>(all[r], pos);
      for (int q = 0; q < ni; ++q) {
        std::string k = get_string(all[r], pos);
        p.ints[k] = get_vector<long long>(all[r], pos);
      }
      for (std::size_t j = 0; j < p.ids.size(); ++j) order.push_back({p.ids[j], {int(r), int(j)}});
    }
    std::sort(order.begin(), order.end());
    errors.run([&] {
      if (int(order.size()) != last - first)
        throw Error(fmt::format("internal: checkpoint chunk [{}, {}) has {} cells", first, last, order.size()),
                    ExitCode::internal);
      std::map<std::string, std::vector<double>> reals;
      std::map<std::string, std::vector<long long>> ints;
      for (const auto& [key, per] : sizes) {
        auto& dst = reals[key];
        for (const auto& o : order) {
          const auto& src = parts[o.second.first].reals.at(key);
          dst.insert(dst.end(), src.begin() + std::size_t(o.second.second) * per,
                     src.begin() + std::size_t(o.second.second + 1) * per);
        }
      }
      for (const auto& [key, per] : kCheckpointInts) {
        auto& dst = ints[key];
        for (const auto& o : order) {
          const auto& src = parts[o.second.first].ints.at(key);
          dst.insert(dst.end(), src.begin() + per * std::size_t(o.second.second),
                     src.begin() + per * std::size_t(o.second.second + 1));
        }
      }
      out->append_cells(first, last - first, reals, ints);
    });
  }
  errors.run([&] { out->commit(); });
  errors.finish();
}

}  // namespace cellfield::solver
