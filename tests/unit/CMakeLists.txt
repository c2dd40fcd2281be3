add_executable(unit_tests test_kernels.cpp)
target_link_libraries(unit_tests PRIVATE thermosph_sph GTest::gtest_main)
