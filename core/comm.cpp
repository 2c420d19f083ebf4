// The one-rank Comm and, in a build with MPI, the world's Comm on MPI_COMM_WORLD.
#include "core/comm.hpp"

#include <cstdio>
#include <cstdlib>
#include <numeric>

#ifdef TUMBLER_HAVE_MPI
#include <mpi.h>
#endif

namespace tumbler {

void Comm::abort(int code) const { std::exit(code); }

std::shared_ptr<Comm> single_rank() {
  static const std::shared_ptr<Comm> one = std::make_shared<Comm>();
  return one;
}

int launcher_ranks() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MV2_COMM_WORLD_SIZE"}) {
    const char* v = std::getenv(var);
    if (v != nullptr && *v != '\0') return std::max(1, std::atoi(v));
  }
  return 1;
}

#ifdef TUMBLER_HAVE_MPI
namespace {

bool g_started = false;  // this process initialised MPI (and finalises it)

class MpiComm final : public Comm {
 public:
  MpiComm() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void max(double* v, int n) const override { MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD); }
  void sum(double* v, int n) const override { MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD); }
  void allgather(const std::vector<double>& mine, std::vector<double>& all, std::vector<int>* counts) const override {
    std::vector<int> n(static_cast<std::size_t>(size_)), off(static_cast<std::size_t>(size_));
    int m = int(mine.size());
    MPI_Allgather(&m, 1, MPI_INT, n.data(), 1, MPI_INT, MPI_COMM_WORLD);
    std::exclusive_scan(n.begin(), n.end(), off.begin(), 0);
    all.resize(std::size_t(off.back() + n.back()));
    MPI_Allgatherv(mine.data(), m, MPI_DOUBLE, all.data(), n.data(), off.data(), MPI_DOUBLE, MPI_COMM_WORLD);
    if (counts != nullptr) *counts = n;
  }
  void alltoall(const std::vector<std::vector<double>>& send, std::vector<std::vector<double>>& recv) const override {
    const std::size_t p = std::size_t(size_);
    std::vector<int> sn(p), rn(p), so(p), ro(p);
    for (std::size_t r = 0; r < p; ++r) sn[r] = r < send.size() ? int(send[r].size()) : 0;
    MPI_Alltoall(sn.data(), 1, MPI_INT, rn.data(), 1, MPI_INT, MPI_COMM_WORLD);
    std::exclusive_scan(sn.begin(), sn.end(), so.begin(), 0);
    std::exclusive_scan(rn.begin(), rn.end(), ro.begin(), 0);
    std::vector<double> sb(std::size_t(so.back() + sn.back())), rb(std::size_t(ro.back() + rn.back()));
    for (std::size_t r = 0; r < p && r < send.size(); ++r) std::copy(send[r].begin(), send[r].end(), sb.begin() + so[r]);
    MPI_Alltoallv(sb.data(), sn.data(), so.data(), MPI_DOUBLE, rb.data(), rn.data(), ro.data(), MPI_DOUBLE, MPI_COMM_WORLD);
    recv.assign(p, {});
    for (std::size_t r = 0; r < p; ++r) recv[r].assign(rb.begin() + ro[r], rb.begin() + ro[r] + rn[r]);
  }
  void exchange(const double* send, const std::vector<int>& send_off, const std::vector<int>& send_n, double* recv,
                const std::vector<int>& recv_off, const std::vector<int>& recv_n) const override {
    requests_.clear();
    for (int r = 0; r < size_; ++r)
      if (recv_n[std::size_t(r)] > 0) {
        requests_.emplace_back();
        MPI_Irecv(recv + recv_off[std::size_t(r)], recv_n[std::size_t(r)], MPI_DOUBLE, r, kTag, MPI_COMM_WORLD, &requests_.back());
      }
    for (int r = 0; r < size_; ++r)
      if (send_n[std::size_t(r)] > 0) {
        requests_.emplace_back();
        MPI_Isend(send + send_off[std::size_t(r)], send_n[std::size_t(r)], MPI_DOUBLE, r, kTag, MPI_COMM_WORLD, &requests_.back());
      }
    MPI_Waitall(int(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
  }
  void broadcast(std::string& bytes, int root) const override {
    long long n = (long long)bytes.size();
    MPI_Bcast(&n, 1, MPI_LONG_LONG, root, MPI_COMM_WORLD);
    bytes.resize(std::size_t(n));
    if (n > 0) MPI_Bcast(bytes.data(), int(n), MPI_CHAR, root, MPI_COMM_WORLD);
  }
  void barrier() const override { MPI_Barrier(MPI_COMM_WORLD); }
  [[noreturn]] void abort(int code) const override {
    std::fflush(stdout);
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, code);
    std::exit(code);
  }
  std::string describe() const override {
    int len = 0;
    char lib[MPI_MAX_LIBRARY_VERSION_STRING];
    MPI_Get_library_version(lib, &len);
    std::string s(lib, std::size_t(len));
    const auto cut = s.find_first_of(",\n");
    if (cut != std::string::npos) s = s.substr(0, cut);
    return std::to_string(size_) + (size_ == 1 ? " rank (" : " ranks (") + s + ")";
  }

 private:
  static constexpr int kTag = 7101;
  int rank_ = 0, size_ = 1;
  mutable std::vector<MPI_Request> requests_;
};

}  // namespace

bool mpi_compiled() { return true; }

void mpi_start(int* argc, char*** argv) {
  int ready = 0;
  MPI_Initialized(&ready);
  if (ready != 0) return;
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  g_started = true;
}

void mpi_stop() {
  int done = 0;
  MPI_Finalized(&done);
  if (g_started && done == 0) MPI_Finalize();
  g_started = false;
}

std::shared_ptr<Comm> world() {
  int ready = 0, done = 0;
  MPI_Initialized(&ready);
  MPI_Finalized(&done);
  if (ready == 0 || done != 0) return single_rank();
  static const std::shared_ptr<Comm> w = std::make_shared<MpiComm>();
  return w;
}
#else
bool mpi_compiled() { return false; }
void mpi_start(int*, char***) {}
void mpi_stop() {}
std::shared_ptr<Comm> world() { return single_rank(); }
#endif

}  // namespace tumbler
