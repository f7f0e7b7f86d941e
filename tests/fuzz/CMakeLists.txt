# libFuzzer targets (clang, -DCOADAPT_FUZZ=ON): every parser and the
# remesher. The top-level CMakeLists instruments all coadapt code with
# -fsanitize=fuzzer-no-link,address,undefined; these link libFuzzer's main.
# Seed corpora: corpus/<target>/. Run: scripts/fuzz [SECONDS].
foreach(target fuzz_medit fuzz_poly fuzz_gmsh fuzz_remesh fuzz_remesh3 fuzz_surface fuzz_surfmesh)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE coadapt::mesh)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  if(TARGET coadapt_gmsh)
    add_dependencies(${target} coadapt_gmsh)
  endif()
endforeach()
add_executable(fuzz_problem fuzz_problem.cpp)
target_link_libraries(fuzz_problem PRIVATE coadapt::solver)
target_link_options(fuzz_problem PRIVATE -fsanitize=fuzzer)
