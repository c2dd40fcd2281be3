add_executable(verification_tests test_patch.cpp test_waves_and_conservation.cpp test_heat_conduction.cpp
                                  test_options.cpp test_patch_3d.cpp test_adiabatic_jc.cpp
                                  test_viscosity_switch.cpp test_stability.cpp
                                  test_coupling.cpp test_fast_paths.cpp test_axisymmetric.cpp
                                  test_three_d.cpp test_total_lagrangian.cpp)
target_include_directories(verification_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(verification_tests PRIVATE THERMOSPH_CASES_DIR="${PROJECT_SOURCE_DIR}/cases")
target_link_libraries(verification_tests PRIVATE thermosph_io GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(verification_tests PROPERTIES LABELS verification ENVIRONMENT ${THERMOSPH_TEST_ENVIRONMENT})
