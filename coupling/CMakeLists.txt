# Thermo-mechanical coupling: plastic-work and viscous heating, conduction on the
# mechanics' particles, the schedule between the explicit and the implicit clocks.
add_library(thermosph_coupling particle_heat_system.cpp thermal_coupling.cpp)
target_link_libraries(thermosph_coupling PUBLIC thermosph_mechanics thermosph_thermal)
