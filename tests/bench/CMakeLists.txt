# Benchmark programs print figures; they are run by hand (see README) and only
# smoke-tested here at a tiny size so that they keep working.
find_path(BENCH_HYPRE_INCLUDE_DIR HYPRE.h PATH_SUFFIXES hypre REQUIRED)
find_library(BENCH_HYPRE_LIBRARY HYPRE REQUIRED)
add_executable(bench_foundation bench_foundation.cpp)
target_include_directories(bench_foundation SYSTEM PRIVATE ${BENCH_HYPRE_INCLUDE_DIR})
target_link_libraries(bench_foundation PRIVATE coadapt::solver ${BENCH_HYPRE_LIBRARY} MPI::MPI_CXX)
add_test(NAME bench.foundation_smoke COMMAND bench_foundation --h 0.05 --refinements 1 --repeat 1)
set_tests_properties(bench.foundation_smoke PROPERTIES ENVIRONMENT "${COADAPT_TEST_ENV}" TIMEOUT 120)
