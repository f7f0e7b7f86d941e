find_package(CGAL 5.5 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)  # the 3D metric's eigen-decompositions
# Gmsh .msh files go through the gmsh library (Debian libgmsh-dev; no CMake config).
find_path(GMSH_INCLUDE_DIR gmsh.h REQUIRED)
find_library(GMSH_LIBRARY gmsh REQUIRED)

add_library(coadapt_mesh
  src/acvt.cpp
  src/boundary_reference.cpp
  src/domain.cpp
  src/expression.cpp
  src/gmsh_loader.cpp
  src/medit_io.cpp
  src/metric.cpp
  src/metric3.cpp
  src/mesh.cpp
  src/mesh_files.cpp
  src/mesh_svg.cpp
  src/predicates.cpp
  src/quality.cpp
  src/remesh.cpp
  src/remesh3.cpp
  src/resources.cpp
  src/spatial_order.cpp
  src/surface.cpp
  src/surface_geometry.cpp
  src/surfmesh.cpp
  src/tet_delaunay.cpp
  src/tet_optimize.cpp
  src/tet_constrained.cpp
  src/tet_quality.cpp
  src/tetmesh.cpp
  src/triangulate.cpp
  src/volume_domain.cpp
  src/volume_mesh.cpp
  src/vtu_io.cpp
  src/work_mesh.cpp)
add_library(coadapt::mesh ALIAS coadapt_mesh)
set_target_properties(coadapt_mesh PROPERTIES EXPORT_NAME mesh OUTPUT_NAME coadapt_mesh)
target_include_directories(coadapt_mesh PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(coadapt_mesh PUBLIC cxx_std_17)
find_package(PNG REQUIRED)
find_library(MUPARSER_LIBRARY muparser REQUIRED)
find_path(MUPARSER_INCLUDE_DIR muParser.h REQUIRED)
target_link_libraries(coadapt_mesh PUBLIC coadapt::common PRIVATE CGAL::CGAL Eigen3::Eigen ${MUPARSER_LIBRARY} PNG::PNG ${CMAKE_DL_LIBS})
target_include_directories(coadapt_mesh SYSTEM PRIVATE ${MUPARSER_INCLUDE_DIR})

# Gmsh files through a plugin loaded on first use (gmsh_io.cpp says why);
# a static build links it in.
if(BUILD_SHARED_LIBS)
  add_library(coadapt_gmsh MODULE src/gmsh_io.cpp)
  target_link_libraries(coadapt_gmsh PRIVATE coadapt_mesh ${GMSH_LIBRARY})
  target_include_directories(coadapt_gmsh SYSTEM PRIVATE ${GMSH_INCLUDE_DIR})
  set_target_properties(coadapt_gmsh PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_LIBRARY_OUTPUT_DIRECTORY})
  target_compile_definitions(coadapt_mesh PRIVATE COADAPT_GMSH_PLUGIN="$<TARGET_FILE_NAME:coadapt_gmsh>")
  install(TARGETS coadapt_gmsh LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
else()
  target_sources(coadapt_mesh PRIVATE src/gmsh_io.cpp)
  target_link_libraries(coadapt_mesh PRIVATE ${GMSH_LIBRARY})
  target_include_directories(coadapt_mesh SYSTEM PRIVATE ${GMSH_INCLUDE_DIR})
endif()
# The remesher's small geometric helpers live in several files: let the
# optimiser inline across them.
include(CheckIPOSupported)
check_ipo_supported(RESULT COADAPT_IPO OUTPUT COADAPT_IPO_MESSAGE LANGUAGES CXX)
if(COADAPT_IPO AND NOT COADAPT_SANITIZE)
  set_property(TARGET coadapt_mesh PROPERTY INTERPROCEDURAL_OPTIMIZATION TRUE)
endif()

# The remesher's arithmetic for the instruction set of the building machine
# (x86-64-v3: AVX2, FMA, BMI2) where it has it: a few % less remeshing time,
# identical meshes. FMA contraction stays off: fusing a*b+c
# changes the rounding that CGAL's interval filters and the in-circumellipse
# tolerance rely on (Geogram's build does the same for its predicates). The
# libraries then run only on such machines: COADAPT_MESH_ARCH=OFF builds
# portable ones. Only this library: deal.II's headers check that their
# vectorisation matches the compiled deal.II.
set(COADAPT_MESH_ARCH AUTO CACHE STRING "Instruction set of coadapt_mesh: AUTO (x86-64-v3 where the host has it) or OFF")
if(COADAPT_MESH_ARCH STREQUAL "AUTO" AND NOT COADAPT_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  try_run(COADAPT_HOST_V3_RUN COADAPT_HOST_V3_COMPILE
    SOURCE_FROM_CONTENT host_v3.cpp
    "int main() { __builtin_cpu_init(); return __builtin_cpu_supports(\"x86-64-v3\") ? 0 : 1; }")
  if(COADAPT_HOST_V3_COMPILE AND COADAPT_HOST_V3_RUN EQUAL 0)
    target_compile_options(coadapt_mesh PRIVATE -march=x86-64-v3 -ffp-contract=off)
    message(STATUS "coadapt_mesh: -march=x86-64-v3 (the host has AVX2/FMA; COADAPT_MESH_ARCH=OFF for portable binaries)")
  endif()
endif()

# An instrumented build is consumed instrumented: programs linking coadapt
# (the package test's consumer too) need the sanitizer runtimes first.
if(COADAPT_SANITIZE AND NOT COADAPT_FUZZ)
  target_link_options(coadapt_mesh INTERFACE -fsanitize=address,undefined)
endif()

install(TARGETS coadapt_mesh EXPORT coadaptTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
