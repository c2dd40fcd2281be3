add_subdirectory(unit)
add_subdirectory(verification)
add_subdirectory(regression)
add_subdirectory(fuzz)
