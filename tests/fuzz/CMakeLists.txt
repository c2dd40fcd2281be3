# A bounded, deterministic mutation fuzzer of the scene reader (label unit: it runs
# in both the Release and the sanitizer builds). Inputs that ever broke the reader
# live in corpus/ and are replayed first.
add_executable(scene_fuzz scene_fuzz.cpp)
target_link_libraries(scene_fuzz PRIVATE thermosph_io)
add_test(NAME scene_fuzz COMMAND scene_fuzz ${PROJECT_SOURCE_DIR}/cases ${CMAKE_CURRENT_SOURCE_DIR}/corpus 400)
set_tests_properties(scene_fuzz PROPERTIES LABELS unit TIMEOUT 300)
