#include "coadapt/solver/mpi.hpp"

#include <HYPRE_utilities.h>
#include <mpi.h>

#include <algorithm>
#include <vector>

namespace coadapt {

namespace {
bool we_initialised_mpi = false;
}

MpiSession::MpiSession(int& argc, char**& argv) {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) {
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    we_initialised_mpi = true;
  }
  HYPRE_Init();
}

MpiSession::~MpiSession() {
  HYPRE_Finalize();
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (we_initialised_mpi && !finalised) MPI_Finalize();
}

int mpi_rank() {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) return 0;
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int mpi_size() {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) return 1;
  int s = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

IndexBlock mpi_block(int n, int rank, int size) {
  const auto at = [&](int r) {
    return static_cast<int>(static_cast<long long>(n) * r / std::max(1, size));
  };
  return {at(rank), at(rank + 1)};
}

void mpi_allgather_blocks(double* data, int n, int stride) {
  const int size = mpi_size();
  if (size == 1) return;
  std::vector<int> counts(size), displs(size);
  for (int r = 0; r < size; ++r) {
    const IndexBlock b = mpi_block(n, r, size);
    counts[r] = (b.last - b.first) * stride;
    displs[r] = b.first * stride;
  }
  MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, data, counts.data(), displs.data(), MPI_DOUBLE,
                 MPI_COMM_WORLD);
}

double mpi_max(double v) {
  if (mpi_size() == 1) return v;
  double out = v;
  MPI_Allreduce(&v, &out, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return out;
}

}  // namespace coadapt
