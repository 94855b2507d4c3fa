add_subdirectory(shared)
add_subdirectory(cooker)
add_subdirectory(solver)
add_subdirectory(calibrate)
