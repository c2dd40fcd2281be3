# regression tests: see test_cli.cmake
