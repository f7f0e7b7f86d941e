# Benchmark programs print figures; they are run by hand (see README) and only
# smoke-tested here at a tiny size so that they keep working.
find_path(BENCH_HYPRE_INCLUDE_DIR HYPRE.h PATH_SUFFIXES hypre REQUIRED)
find_library(BENCH_HYPRE_LIBRARY HYPRE REQUIRED)
add_executable(bench_foundation bench_foundation.cpp)
target_include_directories(bench_foundation SYSTEM PRIVATE ${BENCH_HYPRE_INCLUDE_DIR})
target_link_libraries(bench_foundation PRIVATE coadapt::solver ${BENCH_HYPRE_LIBRARY} MPI::MPI_CXX)
add_test(NAME bench.foundation_smoke COMMAND bench_foundation --h 0.05 --refinements 1 --repeat 1)
set_tests_properties(bench.foundation_smoke PROPERTIES ENVIRONMENT "${COADAPT_TEST_ENV}" TIMEOUT 120)

add_executable(bench_remesh bench_remesh.cpp)
target_link_libraries(bench_remesh PRIVATE coadapt::mesh)
add_test(NAME bench.remesh_smoke COMMAND bench_remesh --sizes small --acvt 2)
set_tests_properties(bench.remesh_smoke PROPERTIES TIMEOUT 120)

find_package(CGAL 5.5 REQUIRED)
add_executable(bench_acvt bench_acvt.cpp)
target_link_libraries(bench_acvt PRIVATE coadapt::mesh CGAL::CGAL)
add_test(NAME bench.acvt_smoke COMMAND bench_acvt --h0 1.5e-3 --H 0.025 --lloyd 3 --lbfgs 3)
set_tests_properties(bench.acvt_smoke PROPERTIES TIMEOUT 120)

add_executable(reference_error reference_error.cpp)
target_link_libraries(reference_error PRIVATE coadapt::adapt)

add_executable(bench_tetmesh bench_tetmesh.cpp)
target_link_libraries(bench_tetmesh PRIVATE coadapt::mesh CGAL::CGAL)
target_include_directories(bench_tetmesh PRIVATE ${PROJECT_SOURCE_DIR}/mesh/src ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(bench_tetmesh PRIVATE COADAPT_BINARY="$<TARGET_FILE:coadapt>")
add_dependencies(bench_tetmesh coadapt)
add_test(NAME bench.tetmesh_smoke COMMAND bench_tetmesh --quick --no-peers)
set_tests_properties(bench.tetmesh_smoke PROPERTIES TIMEOUT 300)

add_executable(bench_remesh3 bench_remesh3.cpp)
target_link_libraries(bench_remesh3 PRIVATE coadapt::mesh nlohmann_json::nlohmann_json)
target_compile_definitions(bench_remesh3 PRIVATE COADAPT_BINARY="$<TARGET_FILE:coadapt>")
add_dependencies(bench_remesh3 coadapt)
add_test(NAME bench.remesh3_smoke COMMAND bench_remesh3 --cubes 4 --scale 0.1 --no-peers)
set_tests_properties(bench.remesh3_smoke PROPERTIES TIMEOUT 300)

add_executable(bench_surfmesh bench_surfmesh.cpp)
target_link_libraries(bench_surfmesh PRIVATE coadapt::mesh)
target_include_directories(bench_surfmesh PRIVATE ${PROJECT_SOURCE_DIR}/mesh/src ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(bench_surfmesh PRIVATE COADAPT_BINARY="$<TARGET_FILE:coadapt>")
add_dependencies(bench_surfmesh coadapt)
add_test(NAME bench.surfmesh_smoke COMMAND bench_surfmesh --scale 0.25 --no-peers)
set_tests_properties(bench.surfmesh_smoke PROPERTIES TIMEOUT 300)

add_executable(bench_distributed bench_distributed.cpp)
target_link_libraries(bench_distributed PRIVATE coadapt::solver nlohmann_json::nlohmann_json MPI::MPI_CXX)
target_compile_definitions(bench_distributed PRIVATE COADAPT_MPIEXEC="${MPIEXEC_EXECUTABLE}")
add_test(NAME bench.distributed_smoke COMMAND bench_distributed --refinements 1 --ranks 1,2)
set_tests_properties(bench.distributed_smoke PROPERTIES ENVIRONMENT "${COADAPT_TEST_ENV}" TIMEOUT 300
  PROCESSORS 2)
