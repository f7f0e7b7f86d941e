find_package(deal.II 9.4 REQUIRED HINTS ${DEAL_II_DIR} /usr/share/cmake/deal.II)
include(${DEAL_II_TARGET_CONFIG})  # the deal.ii targets (without it: "DSO missing libtbb")
find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Hypre ships neither a CMake config nor a pkg-config file on Debian.
find_path(HYPRE_INCLUDE_DIR HYPRE.h PATH_SUFFIXES hypre REQUIRED)
find_library(HYPRE_LIBRARY HYPRE REQUIRED)
add_library(coadapt_hypre INTERFACE)
target_include_directories(coadapt_hypre SYSTEM INTERFACE ${HYPRE_INCLUDE_DIR})
target_link_libraries(coadapt_hypre INTERFACE ${HYPRE_LIBRARY} MPI::MPI_C MPI::MPI_CXX)

# METIS partitions the cells of a distributed system (Debian: no CMake config).
find_path(METIS_INCLUDE_DIR metis.h REQUIRED)
find_library(METIS_LIBRARY metis REQUIRED)

# The problem and its file, without deal.II or MPI: the mesh commands read
# problem files too, and must start at once.
find_package(nlohmann_json 3.10 REQUIRED)
add_library(coadapt_problem
  src/initial_mesh.cpp
  src/parameters.cpp
  src/problem.cpp
  src/solver_names.cpp)
add_library(coadapt::problem ALIAS coadapt_problem)
set_target_properties(coadapt_problem PROPERTIES EXPORT_NAME problem OUTPUT_NAME coadapt_problem)
target_include_directories(coadapt_problem PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(coadapt_problem PUBLIC coadapt::mesh PRIVATE nlohmann_json::nlohmann_json)

add_library(coadapt_solver
  src/eigen_solvers.cpp
  src/fe_problem.cpp
  src/fe_problem3.cpp
  src/hypre_solver.cpp
  src/linear_solver.cpp
  src/mpi.cpp)
add_library(coadapt::solver ALIAS coadapt_solver)
set_target_properties(coadapt_solver PROPERTIES EXPORT_NAME solver OUTPUT_NAME coadapt_solver)
target_include_directories(coadapt_solver PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(coadapt_solver SYSTEM PRIVATE ${DEAL_II_INCLUDE_DIRS} ${METIS_INCLUDE_DIR})
target_compile_definitions(coadapt_solver PRIVATE ${DEAL_II_USER_DEFINITIONS} NDEBUG)
target_link_libraries(coadapt_solver
  PUBLIC coadapt::problem
  PRIVATE deal.ii coadapt_hypre Eigen3::Eigen ${METIS_LIBRARY})

install(TARGETS coadapt_problem coadapt_solver EXPORT coadaptTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
