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

MpiSession::MpiSession(bool threads) {
  if (!underMpiLauncher()) return;
  int inited = 0;
  MPI_Initialized(&inited);
  const int wanted = threads ? MPI_THREAD_SERIALIZED : MPI_THREAD_SINGLE;
  int provided = wanted;
  if (inited == 0) MPI_Init_thread(nullptr, nullptr, wanted, &provided);
  else MPI_Query_thread(&provided);
  m_on = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &m_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &m_size);
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, m_rank, MPI_INFO_NULL, &node);
  MPI_Comm_size(node, &m_nodeSize);
  MPI_Comm_free(&node);
  if (provided < wanted) {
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

void MpiCollective::allgather(const std::vector<double>& mine, std::vector<double>& all,
                              const std::vector<std::size_t>& counts) {
  const auto size = static_cast<std::size_t>(m_mpi.size());
  if (counts.size() != size || counts[static_cast<std::size_t>(m_mpi.rank())] != mine.size())
    throw std::logic_error("allgather: this rank's values do not match the counts");
  std::vector<int> n(size), displs(size);
  std::size_t total = 0;
  for (std::size_t r = 0; r < size; ++r) {
    if (total + counts[r] > static_cast<std::size_t>(INT_MAX)) throw std::length_error("an MPI message above 2^31 values");
    n[r] = static_cast<int>(counts[r]);
    displs[r] = static_cast<int>(total);
    total += counts[r];
  }
  all.resize(total);
  MPI_Allgatherv(mine.data(), static_cast<int>(mine.size()), MPI_DOUBLE, all.data(), n.data(), displs.data(), MPI_DOUBLE,
                 MPI_COMM_WORLD);
  ++m_calls;
  m_sent += static_cast<double>(mine.size() * sizeof(double));
  m_received += static_cast<double>(all.size() * sizeof(double));
}

}  // namespace sphx::cli
