find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

# The demo's problem file (smooth-aniso, adapted), embedded at build time.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/problems/demo.prm)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/problems/demo.prm COADAPT_DEMO_TEXT)
configure_file(demo_problem.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/demo_problem.hpp @ONLY)

# The command line and the mesh commands, shared by both programs.
add_library(coadapt_cli STATIC cli.cpp mesh_commands.cpp tet_commands.cpp surf_commands.cpp)
target_compile_definitions(coadapt_cli PRIVATE COADAPT_VERSION="${PROJECT_VERSION}")
target_link_libraries(coadapt_cli PUBLIC coadapt::problem CLI11::CLI11 PRIVATE nlohmann_json::nlohmann_json)

# `coadapt`: links the mesh layer and the problem file only, so that it
# starts at once; the
# commands that solve run in `coadapt-fem`, which it execs.
add_executable(coadapt coadapt.cpp)
target_link_libraries(coadapt PRIVATE coadapt_cli)
add_executable(coadapt-fem fem_main.cpp)
target_include_directories(coadapt-fem PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(coadapt-fem PRIVATE coadapt_cli coadapt::adapt)
add_dependencies(coadapt coadapt-fem)
if(TARGET coadapt_gmsh)
  add_dependencies(coadapt coadapt_gmsh)
endif()
install(TARGETS coadapt coadapt-fem)
install(DIRECTORY problems/ DESTINATION ${CMAKE_INSTALL_DATADIR}/coadapt/problems)
