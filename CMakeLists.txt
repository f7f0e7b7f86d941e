cmake_minimum_required(VERSION 3.20)
project(coadapt VERSION 0.1.0 LANGUAGES C CXX
  DESCRIPTION "Mesh-solver co-adaptation for elliptic PDEs")

# Release unless asked otherwise: deal.II in Debug is ~50x slower at run time.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Shared libraries keep each layer's third-party dependencies private to it.
option(BUILD_SHARED_LIBS "Build the coadapt libraries shared" ON)
option(COADAPT_BUILD_TESTS "Build the test suite" ON)
option(COADAPT_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(COADAPT_SANITIZE "Build with AddressSanitizer + UBSan (the sanitizer CI build type)" OFF)
option(COADAPT_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; implies ASan + UBSan)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# gold links deal.II programs in ~2 s instead of ~37 s.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_LINK_OPTIONS -fuse-ld=gold)
check_cxx_source_compiles("int main(){return 0;}" COADAPT_HAVE_GOLD)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(COADAPT_HAVE_GOLD AND NOT COADAPT_FUZZ)  # clang + ASan: its own linker
  add_link_options(-fuse-ld=gold)
endif()

# A UBSan finding fails the run (no recovery): tests and fuzzers must not pass over one.
if(COADAPT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "COADAPT_FUZZ needs clang (libFuzzer): configure with CXX=clang++ CC=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  set(COADAPT_SANITIZE ON)
elseif(COADAPT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_INSTALL_RPATH "${CMAKE_INSTALL_FULL_LIBDIR}")

add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wall> $<$<COMPILE_LANGUAGE:CXX>:-Wextra>)

add_subdirectory(common)
add_subdirectory(mesh)
add_subdirectory(solver)
add_subdirectory(adapt)
add_subdirectory(examples)

if(COADAPT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(COADAPT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Exported package: find_package(coadapt) from the build tree or an install.
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/coadaptConfig.cmake.in
  ${PROJECT_BINARY_DIR}/coadaptConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/coadapt)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/coadaptConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
export(EXPORT coadaptTargets NAMESPACE coadapt:: FILE ${PROJECT_BINARY_DIR}/coadaptTargets.cmake)
install(EXPORT coadaptTargets NAMESPACE coadapt:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/coadapt)
install(FILES ${PROJECT_BINARY_DIR}/coadaptConfig.cmake ${PROJECT_BINARY_DIR}/coadaptConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/coadapt)
