#pragma once
/// \file mpi.hpp
/// MPI and Hypre start-up without MPI types in public headers.

namespace coadapt {

/// Initialises MPI (when not yet initialised) and Hypre for the lifetime of
/// the object, and finalises both at its end. One per program, in `main`.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};

/// Rank in and size of MPI_COMM_WORLD (0 and 1 before initialisation).
int mpi_rank();
int mpi_size();
/// Largest value of `v` over all ranks (v itself without MPI).
double mpi_max(double v);

/// The block [first, last) of n items that rank `rank` of `size` takes:
/// contiguous and balanced (block r starts at ⌊n r / size⌋).
struct IndexBlock {
  int first = 0, last = 0;
};
IndexBlock mpi_block(int n, int rank, int size);
/// This rank's block of n items (all of them without MPI).
inline IndexBlock mpi_own_block(int n) { return mpi_block(n, mpi_rank(), mpi_size()); }
/// `data` holds n items of `stride` doubles, and each rank has filled the
/// items of its own block (`mpi_own_block`); on return every rank holds all
/// of them. Collective over MPI_COMM_WORLD; nothing to do on one rank.
void mpi_allgather_blocks(double* data, int n, int stride);

}  // namespace coadapt
