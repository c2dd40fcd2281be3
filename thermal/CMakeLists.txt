# Implicit SPH heat conduction (issue #3) lands here: the sparse conduction
# operator, thermal boundary conditions, and solver/ (the only SUNDIALS code).
