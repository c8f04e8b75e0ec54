#pragma once
// The processes of a run and what they say to each other (docs/parallel.md).
// A run on one process uses SerialComm, which needs no MPI; an MPI build adds
// the communicator over MPI_COMM_WORLD (world_comm()). The solver talks only
// through this interface, so the serial build does not depend on MPI.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cellfield::solver {

// Bytes for one peer, with a tag telling apart several messages between the
// same two processes.
struct Message {
  int peer = 0;
  int tag = 0;
  std::vector<char> bytes;
};

class Comm {
 public:
  virtual ~Comm() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Collectives over every process (each one called by all of them, in the
  // same order). Element by element, in place; exact, so their results do not
  // depend on the number of processes.
  virtual void max(double* v, int n) const = 0;
  virtual void min(long long* v, int n) const = 0;
  virtual void sum(std::int64_t* v, int n) const = 0;
  virtual void broadcast(std::string& s, int root) const = 0;
  // Each process's bytes on `root`, in rank order (empty elsewhere).
  virtual std::vector<std::vector<char>> gather(const std::vector<char>& mine, int root) const = 0;
  // Point to point between neighbours: sends every message of `out` and
  // receives one message for each (peer, tag) of `in` (sizes need not be known).
  virtual void exchange(std::vector<Message>& out, std::vector<Message>& in) const = 0;
  // Ends every process of the run at once with `code` (a failure on one process).
  [[noreturn]] virtual void abort(int code) const = 0;
};

class SerialComm final : public Comm {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  void max(double*, int) const override {}
  void min(long long*, int) const override {}
  void sum(std::int64_t*, int) const override {}
  void broadcast(std::string&, int) const override {}
  std::vector<std::vector<char>> gather(const std::vector<char>& mine, int) const override { return {mine}; }
  void exchange(std::vector<Message>& out, std::vector<Message>& in) const override;
  [[noreturn]] void abort(int code) const override;
};

// The communicator of this run: MPI_COMM_WORLD when the program was started by
// mpirun (and built with MPI), otherwise a SerialComm.
std::shared_ptr<const Comm> world_comm();
std::shared_ptr<const Comm> serial_comm();

// Starts MPI when the process was launched by mpirun/srun (their environment
// variables) and the build has MPI; returns whether it did. finalize_parallel()
// ends it. Both are no-ops otherwise.
bool init_parallel(int* argc, char*** argv);
void finalize_parallel();
// Whether this build can run on several processes.
bool have_mpi();

// Sums over every cell of every process of k numbers per cell, exact and the
// same whatever the distribution of the cells: values[c * k + e] is entry e of
// local cell c; n_total the number of cells of the run (all processes). Each
// entry is rounded to a fixed point set by its largest magnitude over all
// cells (62 - log2 n_total bits below it) and summed as integers
// (docs/parallel.md, "Determinism"). An entry with a non-finite value sums to NaN.
std::vector<double> exact_sums(const Comm& comm, const double* values, int n_local, int k, long n_total);

}  // namespace cellfield::solver

namespace cellfield::solver {

// Errors that every process raises at the same point with the same message (a
// failure agreed through the communicator, a check of the input that every
// process makes alike): mark_agreed() before throwing one lets the program end
// cleanly on every process, the message printed once (by process 0); any
// other error on one process ends all of them at once (Comm::abort).
void mark_agreed();
bool error_agreed();

}  // namespace cellfield::solver
