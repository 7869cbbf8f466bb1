#include "mpi_session.hpp"

#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <climits>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace sphx::cli {

bool underMpiLauncher() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

MpiSession::MpiSession() {
  if (!underMpiLauncher()) return;
  int inited = 0;
  MPI_Initialized(&inited);
  int provided = MPI_THREAD_SERIALIZED;
  if (inited == 0) MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
  else MPI_Query_thread(&provided);
  m_on = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &m_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &m_size);
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    m_on = false;
    throw std::runtime_error("this MPI library does not let OpenMP threads make MPI calls one at a time "
                             "(MPI_THREAD_SERIALIZED)");
  }
}

MpiSession::~MpiSession() {
  if (m_on) MPI_Finalize();
}

bool MpiSession::anyFailed(bool failed) const {
  if (!m_on) return failed;
  int mine = failed ? 1 : 0, any = 0;
  MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return any != 0;
}

void MpiSession::abort(int code) const {
  if (m_on) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

void MpiCollective::allgather(const std::vector<double>& mine, std::vector<double>& all) {
  const int size = m_mpi.size();
  if (mine.size() > static_cast<std::size_t>(INT_MAX)) throw std::length_error("an MPI message above 2^31 values");
  const int count = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(size)), displs(static_cast<std::size_t>(size));
  MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  long total = 0;
  for (int r = 0; r < size; ++r) {
    displs[static_cast<std::size_t>(r)] = static_cast<int>(total);
    total += counts[static_cast<std::size_t>(r)];
  }
  if (total > INT_MAX) throw std::length_error("an MPI message above 2^31 values");
  all.resize(static_cast<std::size_t>(total));
  MPI_Allgatherv(mine.data(), count, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, MPI_COMM_WORLD);
  ++m_calls;
  m_sent += static_cast<double>(mine.size() * sizeof(double));
  m_received += static_cast<double>(all.size() * sizeof(double));
}

}  // namespace sphx::cli
