add_executable(unit_tests test_kernels.cpp test_neighbours.cpp test_interpolation.cpp test_material.cpp
                          test_scene_parser.cpp test_conduction_operator.cpp test_amg_cycle.cpp
                          test_body_shape.cpp test_heat_vector.cpp test_vtk_output.cpp
                          test_runtime_defaults.cpp test_row_accumulator.cpp test_thread_team.cpp
                          test_step.cpp test_bench_args.cpp test_row_stencils.cpp)
target_include_directories(unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR})
target_link_libraries(unit_tests PRIVATE thermosph_io SUNDIALS::nvecserial ${VTK_LIBRARIES} GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(unit_tests PROPERTIES LABELS unit ENVIRONMENT ${THERMOSPH_TEST_ENVIRONMENT})
