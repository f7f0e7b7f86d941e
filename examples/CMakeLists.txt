find_package(CLI11 CONFIG REQUIRED)

# The demo's problem file (smooth-aniso, adapted), embedded at build time.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/problems/demo.prm)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/problems/demo.prm COADAPT_DEMO_TEXT)
configure_file(demo_problem.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/demo_problem.hpp @ONLY)

find_package(nlohmann_json 3.10 REQUIRED)
add_executable(coadapt coadapt.cpp metric_commands.cpp)
target_include_directories(coadapt PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_compile_definitions(coadapt PRIVATE COADAPT_VERSION="${PROJECT_VERSION}")
target_link_libraries(coadapt PRIVATE coadapt::adapt CLI11::CLI11 nlohmann_json::nlohmann_json)
install(TARGETS coadapt)
install(DIRECTORY problems/ DESTINATION ${CMAKE_INSTALL_DATADIR}/coadapt/problems)
