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

}  // namespace coadapt
