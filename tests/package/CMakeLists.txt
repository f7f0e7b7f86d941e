# A downstream project: finds the installed/exported coadapt package and
# links coadapt::adapt, with none of CGAL, deal.II, Hypre or MPI in sight.
cmake_minimum_required(VERSION 3.20)
project(coadapt_consumer LANGUAGES CXX)
find_package(coadapt REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE coadapt::adapt)
