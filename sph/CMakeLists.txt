add_library(thermosph_sph neighbour_list.cpp pair_kernel.cpp runtime_defaults.cpp thread_team.cpp)
find_package(Threads REQUIRED)
target_include_directories(thermosph_sph PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(thermosph_sph PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX Threads::Threads)
