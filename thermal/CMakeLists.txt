# thermal/: the SPH conduction operator and boundary conditions (Eigen only);
# thermal/solver/: CVODE with KLU, CHOLMOD or Krylov (Jacobi or hypre BoomerAMG),
# the only code that includes SUNDIALS, SuiteSparse or hypre.
add_library(thermosph_thermal conduction_operator.cpp conduction_problem.cpp heat_integrator.cpp
            solver/cvode_heat_integrator.cpp solver/klu_timing.cpp solver/cholmod_newton_solver.cpp
            solver/amg_preconditioner.cpp solver/amg_cycle.cpp solver/heat_vector.cpp)
target_link_libraries(thermosph_thermal PUBLIC thermosph_sph
                      PRIVATE SUNDIALS::cvode SUNDIALS::sunlinsolklu SUNDIALS::sunlinsolspgmr
                              SUNDIALS::sunlinsolpcg SUNDIALS::sunmatrixsparse SUNDIALS::nvecserial
                              thermosph::cholmod thermosph::hypre)
