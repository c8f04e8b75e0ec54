// The communicator over MPI_COMM_WORLD (built with CELLFIELD_MPI).
#include <mpi.h>

#include <cstdlib>
#include <fmt/format.h>

#include "cellfield/io/error.hpp"
#include "cellfield/solver/comm.hpp"

namespace cellfield::solver {

namespace {

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) {
    char msg[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(rc, msg, &len);
    throw Error(fmt::format("MPI: {} failed: {}", what, std::string(msg, len)), ExitCode::runtime);
  }
}

class MpiComm final : public Comm {
 public:
  MpiComm() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void max(double* v, int n) const override {
    check(MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce(max)");
  }
  void min(long long* v, int n) const override {
    check(MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_LONG_LONG, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce(min)");
  }
  void sum(std::int64_t* v, int n) const override {
    check(MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD), "MPI_Allreduce(sum)");
  }
  void broadcast(std::string& s, int root) const override {
    long long n = (long long)s.size();
    check(MPI_Bcast(&n, 1, MPI_LONG_LONG, root, MPI_COMM_WORLD), "MPI_Bcast");
    s.resize(std::size_t(n));
    if (n > 0) check(MPI_Bcast(s.data(), int(n), MPI_CHAR, root, MPI_COMM_WORLD), "MPI_Bcast");
  }
  std::vector<std::vector<char>> gather(const std::vector<char>& mine, int root) const override {
    int n = int(mine.size());
    std::vector<int> counts(rank_ == root ? size_ : 0), displs;
    check(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, root, MPI_COMM_WORLD), "MPI_Gather");
    std::vector<char> all;
    if (rank_ == root) {
      displs.resize(size_);
      long total = 0;
      for (int r = 0; r < size_; ++r) displs[r] = int(total), total += counts[r];
      all.resize(std::size_t(total));
    }
    check(
        MPI_Gatherv(mine.data(), n, MPI_CHAR, all.data(), counts.data(), displs.data(), MPI_CHAR, root, MPI_COMM_WORLD),
        "MPI_Gatherv");
    std::vector<std::vector<char>> out;
    if (rank_ == root)
      for (int r = 0; r < size_; ++r) out.emplace_back(all.begin() + displs[r], all.begin() + displs[r] + counts[r]);
    return out;
  }
  void exchange(std::vector<Message>& out, std::vector<Message>& in) const override {
    std::vector<MPI_Request> req(out.size());
    for (std::size_t k = 0; k < out.size(); ++k)
      check(MPI_Isend(out[k].bytes.data(), int(out[k].bytes.size()), MPI_CHAR, out[k].peer, out[k].tag, MPI_COMM_WORLD,
                      &req[k]),
            "MPI_Isend");
    for (auto& m : in) {
      MPI_Status st;
      check(MPI_Probe(m.peer, m.tag, MPI_COMM_WORLD, &st), "MPI_Probe");
      int count = 0;
      MPI_Get_count(&st, MPI_CHAR, &count);
      m.bytes.resize(std::size_t(count));
      check(MPI_Recv(m.bytes.data(), count, MPI_CHAR, m.peer, m.tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
    }
    if (!req.empty()) check(MPI_Waitall(int(req.size()), req.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
  }
  [[noreturn]] void abort(int code) const override {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);
  }

 private:
  int rank_ = 0, size_ = 1;
};

bool launched_by_mpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "SLURM_STEP_NUM_TASKS", "MPI_LOCALNRANKS"})
    if (std::getenv(v)) return true;
  return false;
}

}  // namespace

bool have_mpi() { return true; }

bool init_parallel(int* argc, char*** argv) {
  if (!launched_by_mpirun()) return false;
  int provided = 0;
  // Only the main thread calls MPI (outside the OpenMP regions).
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  return true;
}

void finalize_parallel() {
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  MPI_Finalized(&fin);
  if (init && !fin) MPI_Finalize();
}

std::shared_ptr<const Comm> world_comm() {
  int init = 0;
  MPI_Initialized(&init);
  if (!init) return serial_comm();
  static const std::shared_ptr<const Comm> c = std::make_shared<MpiComm>();
  return c;
}

}  // namespace cellfield::solver
