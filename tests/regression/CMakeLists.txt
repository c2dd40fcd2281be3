# End-to-end checks of the `thermosph` program: exit codes, error messages, no
# half-written output, and a small bar-on-wall run against stored observables.
find_package(Python3 COMPONENTS Interpreter)
set(PY /usr/bin/python3)
add_test(NAME regression_cli
         COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/run_cli_checks.py $<TARGET_FILE:thermosph>
                 ${PROJECT_SOURCE_DIR}/cases ${CMAKE_CURRENT_SOURCE_DIR}/../data)
set_tests_properties(regression_cli PROPERTIES LABELS regression TIMEOUT 300)
