// GoogleTest main for every coadapt test program: MPI and Hypre are set up
// once, so the same binaries run alone or under mpirun.
#include <gtest/gtest.h>

#include "coadapt/solver/mpi.hpp"

int main(int argc, char** argv) {
  coadapt::MpiSession mpi(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  if (coadapt::mpi_rank() != 0) {
    // Only rank 0 reports; the others still run every test (collectives).
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  return RUN_ALL_TESTS();
}
