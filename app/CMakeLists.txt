add_library(thermosph_runner runner.cpp thermal_run.cpp interrupt.cpp)
target_link_libraries(thermosph_runner PUBLIC thermosph_io thermosph_mechanics thermosph_thermal thermosph_coupling)
add_executable(thermosph main.cpp)
target_link_libraries(thermosph PRIVATE thermosph_runner CLI11::CLI11)
