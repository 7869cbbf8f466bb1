#pragma once
// MPI for the commands that can run under a launcher (sphx study, sphx sweep): initialised only when
// mpirun started this process, so a plain run never touches MPI. The C API only (mpi_session.cpp).
#include <vector>

#include "sphx/sweep_shared.hpp"

namespace sphx::cli {

// Whether mpirun (OpenMPI, or a PMI launcher) started this process.
bool underMpiLauncher();

class MpiSession {
 public:
  // MPI_Init under a launcher, nothing otherwise. `threads`: OpenMP threads will make MPI calls, one at a
  // time (MPI_THREAD_SERIALIZED: the shared sweep's optima exchange from whichever thread runs the probe).
  explicit MpiSession(bool threads = false);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  bool on() const noexcept { return m_on; }
  int rank() const noexcept { return m_rank; }
  int size() const noexcept { return m_size; }
  int nodeSize() const noexcept { return m_nodeSize; }  // the ranks on this rank's node (shared memory)
  // Every rank's flag, or-ed: one failing rank ends the run everywhere.
  bool anyFailed(bool failed) const;
  // Ends every rank at once (a rank failing inside a collective computation): MPI_Abort.
  [[noreturn]] void abort(int code) const;

 private:
  bool m_on = false;
  int m_rank = 0, m_size = 1, m_nodeSize = 1;
};

// The shared sweep's collective over MPI_COMM_WORLD.
class MpiCollective final : public Collective {
 public:
  explicit MpiCollective(const MpiSession& mpi) : m_mpi(mpi) {}
  int rank() const override { return m_mpi.rank(); }
  int size() const override { return m_mpi.size(); }
  void allgather(const std::vector<double>& mine, std::vector<double>& all,
                 const std::vector<std::size_t>& counts) override;
  // What it has exchanged so far: collective calls, and the bytes this rank sent and received.
  long calls() const noexcept { return m_calls; }
  double bytesSent() const noexcept { return m_sent; }
  double bytesReceived() const noexcept { return m_received; }

 private:
  const MpiSession& m_mpi;
  long m_calls = 0;
  double m_sent = 0.0, m_received = 0.0;
};

}  // namespace sphx::cli
