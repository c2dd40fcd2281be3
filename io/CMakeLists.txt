add_library(thermosph_io scene_parser.cpp scene_builder.cpp conduction_builder.cpp atomic_file.cpp vtk_output.cpp checkpoint.cpp)
target_link_libraries(thermosph_io PUBLIC thermosph_mechanics thermosph_thermal thermosph_coupling nlohmann_json::nlohmann_json
                      PRIVATE tomlplusplus::tomlplusplus ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS thermosph_io MODULES ${VTK_LIBRARIES})
