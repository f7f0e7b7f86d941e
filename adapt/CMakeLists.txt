find_package(nlohmann_json 3.10 REQUIRED)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(coadapt_adapt
  src/adaptive_loop.cpp
  src/adaptive_loop3.cpp
  src/convergence_table.cpp
  src/cycle_records.cpp
  src/diagnostics.cpp
  src/error_metric.cpp
  src/error_metric3.cpp
  src/estimators.cpp
  src/estimators3.cpp
  src/policy.cpp
  src/recovery.cpp
  src/recovery3.cpp
  src/study.cpp
  src/svg_plot.cpp)
add_library(coadapt::adapt ALIAS coadapt_adapt)
set_target_properties(coadapt_adapt PROPERTIES EXPORT_NAME adapt OUTPUT_NAME coadapt_adapt)
target_include_directories(coadapt_adapt PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(coadapt_adapt PRIVATE COADAPT_VERSION="${PROJECT_VERSION}")
target_link_libraries(coadapt_adapt
  PUBLIC coadapt::mesh coadapt::solver
  PRIVATE nlohmann_json::nlohmann_json Eigen3::Eigen)

install(TARGETS coadapt_adapt EXPORT coadaptTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
