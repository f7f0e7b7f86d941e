find_package(GTest REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)

# Sanitized builds run several times slower: longer per-test timeouts.
if(COADAPT_SANITIZE)
  set(COADAPT_TEST_TIMEOUT 1500)
else()
  set(COADAPT_TEST_TIMEOUT 300)
endif()

# Every test may start MPI (Hypre needs it); as root OpenMPI needs both flags.
set(COADAPT_TEST_ENV
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_MCA_btl_vader_single_copy_mechanism=none)

add_library(coadapt_test_main OBJECT test_main.cpp)
target_link_libraries(coadapt_test_main PUBLIC coadapt::solver GTest::gtest)

# coadapt_test(NAME SOURCES... [LIBS ...]): one GoogleTest program, registered
# test by test with CTest.
include(GoogleTest)
function(coadapt_test name)
  cmake_parse_arguments(T "" "" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    COADAPT_PROBLEMS_DIR="${PROJECT_SOURCE_DIR}/examples/problems"
    COADAPT_BINARY="$<TARGET_FILE:coadapt>")
  target_link_libraries(${name} PRIVATE coadapt_test_main coadapt::adapt GTest::gtest ${T_LIBS})
  if(TARGET coadapt_gmsh)
    add_dependencies(${name} coadapt_gmsh)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "${COADAPT_TEST_ENV}"
    TIMEOUT ${COADAPT_TEST_TIMEOUT} LABELS "${T_LABELS}")
endfunction()

coadapt_test(test_mesh mesh/test_mesh.cpp mesh/test_domain.cpp mesh/test_medit.cpp mesh/test_metric.cpp mesh/test_metric3.cpp mesh/test_remesh3.cpp mesh/test_metric3.cpp
  mesh/test_remesh.cpp mesh/test_work_mesh.cpp mesh/test_formats.cpp mesh/test_mesh_svg.cpp mesh/test_acvt.cpp mesh/test_expression.cpp mesh/test_boundary_curves.cpp mesh/test_tetmesh.cpp mesh/test_surfmesh.cpp LIBS ${GMSH_LIBRARY})
target_include_directories(test_mesh PRIVATE ${PROJECT_SOURCE_DIR}/mesh/src)
target_include_directories(test_mesh SYSTEM PRIVATE ${GMSH_INCLUDE_DIR})
target_compile_definitions(test_mesh PRIVATE COADAPT_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# GMP (a CGAL dependency): exact rationals, the reference of the orientation filter test.
target_link_libraries(test_mesh PRIVATE gmp)
coadapt_test(test_solver solver/test_problem_file.cpp solver/test_fe.cpp solver/test_fe3.cpp solver/test_linear_solver.cpp)
coadapt_test(test_adapt adapt/test_recovery.cpp adapt/test_recovery3.cpp adapt/test_error_metric3.cpp adapt/test_estimators3.cpp adapt/test_adaptive_loop3.cpp adapt/test_policy.cpp adapt/test_adaptive_loop.cpp
  LIBS nlohmann_json::nlohmann_json)
# Convergence-table regression (own main: --update-expected).
add_executable(test_regression regression/test_regression.cpp)
target_compile_definitions(test_regression PRIVATE
  COADAPT_PROBLEMS_DIR="${PROJECT_SOURCE_DIR}/examples/problems"
  COADAPT_EXPECTED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/regression/expected")
target_link_libraries(test_regression PRIVATE coadapt::adapt GTest::gtest nlohmann_json::nlohmann_json)
gtest_discover_tests(test_regression DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "${COADAPT_TEST_ENV}" TIMEOUT ${COADAPT_TEST_TIMEOUT})

coadapt_test(test_driver driver/test_driver.cpp LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_driver coadapt)
# The long stress cases: `ctest -LE stress` leaves them out of a quick run.
coadapt_test(test_stress driver/test_stress.cpp LIBS nlohmann_json::nlohmann_json LABELS stress)
add_dependencies(test_stress coadapt)

# Two ranks: the distributed AMG solve equals the one-rank solve.
add_executable(test_mpi solver/test_mpi.cpp)
target_link_libraries(test_mpi PRIVATE coadapt_test_main GTest::gtest)
add_test(NAME mpi.two_ranks_equal_one
  COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:test_mpi>)
add_test(NAME mpi.driver_solve_two_ranks
  COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:coadapt> solve
          ${PROJECT_SOURCE_DIR}/examples/problems/poisson.prm --set Adaptation/cycles=3 --quiet
          --output ${CMAKE_CURRENT_BINARY_DIR}/mpi-out)
set_tests_properties(mpi.two_ranks_equal_one mpi.driver_solve_two_ranks PROPERTIES
  ENVIRONMENT "${COADAPT_TEST_ENV}" TIMEOUT ${COADAPT_TEST_TIMEOUT} PROCESSORS 2)

# The distributed system (each rank assembles its own rows) equals the
# serial one, on 2 ranks and on 3 (oversubscribed on 2 cores).
add_executable(test_distributed solver/test_distributed.cpp)
target_include_directories(test_distributed PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_distributed PRIVATE
  COADAPT_PROBLEMS_DIR="${PROJECT_SOURCE_DIR}/examples/problems")
target_link_libraries(test_distributed PRIVATE coadapt_test_main coadapt::adapt GTest::gtest
  MPI::MPI_CXX)
foreach(ranks 2 3)
  add_test(NAME mpi.distributed_${ranks}_ranks
    COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} $<TARGET_FILE:test_distributed>)
  set_tests_properties(mpi.distributed_${ranks}_ranks PROPERTIES
    ENVIRONMENT "${COADAPT_TEST_ENV};OMPI_MCA_rmaps_base_oversubscribe=1"
    TIMEOUT ${COADAPT_TEST_TIMEOUT} PROCESSORS 2)
endforeach()

# find_package(coadapt) from the build tree, in a project of its own.
add_test(NAME package.find_package_and_link
  COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/package
          -DBINARY=${CMAKE_CURRENT_BINARY_DIR}/package-build -Dcoadapt_DIR=${PROJECT_BINARY_DIR}
          -DGENERATOR=${CMAKE_GENERATOR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run.cmake)
set_tests_properties(package.find_package_and_link PROPERTIES ENVIRONMENT "${COADAPT_TEST_ENV}" TIMEOUT ${COADAPT_TEST_TIMEOUT})

if(COADAPT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The equal-error interpolation of scripts/suite and scripts/suite-work.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME scripts.equal_error COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_equal_error.py)
endif()
