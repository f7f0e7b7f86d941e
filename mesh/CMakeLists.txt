find_package(CGAL 5.5 REQUIRED)

add_library(coadapt_mesh
  src/domain.cpp
  src/medit_io.cpp
  src/mesh.cpp
  src/predicates.cpp
  src/quality.cpp
  src/spatial_order.cpp
  src/triangulate.cpp)
add_library(coadapt::mesh ALIAS coadapt_mesh)
set_target_properties(coadapt_mesh PROPERTIES EXPORT_NAME mesh OUTPUT_NAME coadapt_mesh)
target_include_directories(coadapt_mesh PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(coadapt_mesh PUBLIC cxx_std_17)
target_link_libraries(coadapt_mesh PRIVATE CGAL::CGAL)

install(TARGETS coadapt_mesh EXPORT coadaptTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
