# Benchmarks and studies, run by hand (never part of ctest): see bench/README.md.
add_executable(heat_work_precision heat_work_precision.cpp)
target_link_libraries(heat_work_precision PRIVATE thermosph_thermal)
target_compile_definitions(heat_work_precision PRIVATE THERMOSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(heat_scaling heat_scaling.cpp)
target_link_libraries(heat_scaling PRIVATE thermosph_runner nlohmann_json::nlohmann_json)
target_compile_definitions(heat_scaling PRIVATE THERMOSPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(amg_cycle amg_cycle.cpp)
target_link_libraries(amg_cycle PRIVATE thermosph_thermal)
target_include_directories(amg_cycle PRIVATE ${PROJECT_SOURCE_DIR})
target_include_directories(heat_work_precision PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(mechanics_passes mechanics_passes.cpp)
target_link_libraries(mechanics_passes PRIVATE thermosph_runner)

add_executable(core_sharing core_sharing.cpp)
target_link_libraries(core_sharing PRIVATE OpenMP::OpenMP_CXX)
