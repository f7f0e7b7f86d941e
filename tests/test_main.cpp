// GoogleTest main for every coadapt test program: MPI and Hypre are set up
// once, so the same binaries run alone or under mpirun.
#include <gtest/gtest.h>

#include <cstdio>

#include "coadapt/solver/mpi.hpp"

int main(int argc, char** argv) {
  coadapt::MpiSession mpi(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  if (coadapt::mpi_rank() != 0) {
    // Only rank 0 reports; the others still run every test (collectives).
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int status = RUN_ALL_TESTS();
  // A failure on another rank would otherwise go unexplained.
  if (coadapt::mpi_rank() != 0 && status != 0) {
    const auto& unit = *::testing::UnitTest::GetInstance();
    for (int i = 0; i < unit.total_test_suite_count(); ++i) {
      const auto& suite = *unit.GetTestSuite(i);
      for (int j = 0; j < suite.total_test_count(); ++j) {
        const auto& test = *suite.GetTestInfo(j);
        if (!test.result()->Failed()) continue;
        for (int k = 0; k < test.result()->total_part_count(); ++k)
          if (test.result()->GetTestPartResult(k).failed())
            std::fprintf(stderr, "rank %d: %s.%s failed: %s\n", coadapt::mpi_rank(), suite.name(),
                         test.name(), test.result()->GetTestPartResult(k).summary());
      }
    }
  }
  return status;
}
