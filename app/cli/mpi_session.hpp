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
  MpiSession();  // MPI_Init_thread with MPI_THREAD_SERIALIZED under a launcher (the shared sweep's optima
                 // call it from whichever OpenMP thread runs the probe); nothing otherwise
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  bool on() const noexcept { return m_on; }
  int rank() const noexcept { return m_rank; }
  int size() const noexcept { return m_size; }
  // Every rank's flag, or-ed: one failing rank ends the run everywhere.
  bool anyFailed(bool failed) const;
  // Ends every rank at once (a rank failing inside a collective computation): MPI_Abort.
  [[noreturn]] void abort(int code) const;

 private:
  bool m_on = false;
  int m_rank = 0, m_size = 1;
};

// The shared sweep's collective over MPI_COMM_WORLD.
class MpiCollective final : public Collective {
 public:
  explicit MpiCollective(const MpiSession& mpi) : m_mpi(mpi) {}
  int rank() const override { return m_mpi.rank(); }
  int size() const override { return m_mpi.size(); }
  void allgather(const std::vector<double>& mine, std::vector<double>& all) override;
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
