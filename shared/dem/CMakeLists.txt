# The cohesive beam kernel (eq. 10) and its global assembly: shared so the calibrator links
# them without the solver.
fdem_add_library(fdem_beam SOURCES beam_kernel.cpp beam_assembly.cpp DEPS fdem_geometry fdem_util)
