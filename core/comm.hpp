// The ranks of a run and what they say to each other. A run on one process has one rank and
// every call is a copy; core/comm_mpi.cpp implements the same calls on MPI (a build with MPI,
// started under mpirun). The kernels never include MPI: the stepper speaks through this
// interface, in host buffers of doubles (ids, species and counts travel as doubles: exact
// below 2^53).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tumbler {

class Comm {
 public:
  virtual ~Comm() = default;
  virtual int rank() const { return 0; }
  virtual int size() const { return 1; }
  // In place, over every rank.
  virtual void max(double* v, int n) const { (void)v; (void)n; }
  virtual void sum(double* v, int n) const { (void)v; (void)n; }
  // Every rank's `mine`, rank by rank, into `all`; counts[r]: rank r's length.
  virtual void allgather(const std::vector<double>& mine, std::vector<double>& all, std::vector<int>* counts = nullptr) const {
    all = mine;
    if (counts != nullptr) *counts = {int(mine.size())};
  }
  // send[r] goes to rank r; recv[r] is what rank r sent here (sizes exchanged first).
  virtual void alltoall(const std::vector<std::vector<double>>& send, std::vector<std::vector<double>>& recv) const { recv = send; }
  // Point to point with sizes known on both sides: send + send_off[r] (send_n[r] values) to
  // rank r, recv + recv_off[r] (recv_n[r]) from it; ranks with nothing to say are skipped.
  virtual void exchange(const double* send, const std::vector<int>& send_off, const std::vector<int>& send_n, double* recv,
                        const std::vector<int>& recv_off, const std::vector<int>& recv_n) const {
    for (std::size_t k = 0; k < std::size_t(send_n.empty() ? 0 : send_n[0]); ++k) recv[std::size_t(recv_off[0]) + k] = send[std::size_t(send_off[0]) + k];
    (void)recv_n;
  }
  // Rank root's bytes to every rank.
  virtual void broadcast(std::string& bytes, int root) const { (void)bytes; (void)root; }
  virtual void barrier() const {}
  // Ends every rank's process with this exit code (a rank that cannot go on takes the run down).
  [[noreturn]] virtual void abort(int code) const;
  virtual std::string describe() const { return "1 rank (no MPI)"; }

  // Convenience: one value.
  double max(double v) const { max(&v, 1); return v; }
  double sum(double v) const { sum(&v, 1); return v; }
  bool any(bool b) const { return max(b ? 1.0 : 0.0) > 0.5; }
};

// The one-rank Comm (shared: it holds nothing).
std::shared_ptr<Comm> single_rank();

// The world: MPI's when this build has MPI and the process was started by mpirun (or
// mpi_start() was called), the one-rank Comm otherwise. mpi_start() initialises MPI when it
// can and should (a launcher's rank variables are set); mpi_stop() finalises it.
std::shared_ptr<Comm> world();
void mpi_start(int* argc, char*** argv);
void mpi_stop();
bool mpi_compiled();
// A launcher's rank count from its environment (1 if none): known before MPI starts.
int launcher_ranks();

}  // namespace tumbler
