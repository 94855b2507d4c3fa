add_subdirectory(cooker)
add_subdirectory(fem)
add_subdirectory(dem)
add_subdirectory(calibrate)
