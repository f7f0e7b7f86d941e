# The error types and checking macros every layer shares (header-only).
add_library(coadapt_common INTERFACE)
add_library(coadapt::common ALIAS coadapt_common)
set_target_properties(coadapt_common PROPERTIES EXPORT_NAME common)
target_include_directories(coadapt_common INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(coadapt_common INTERFACE cxx_std_17)
install(TARGETS coadapt_common EXPORT coadaptTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
