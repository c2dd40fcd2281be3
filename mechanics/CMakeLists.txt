add_library(thermosph_mechanics material.cpp integrator.cpp walls.cpp continuum.cpp forces.cpp viscosity_switch.cpp plan.cpp body_shape.cpp geometry.cpp total_lagrangian.cpp)
target_link_libraries(thermosph_mechanics PUBLIC thermosph_sph)
