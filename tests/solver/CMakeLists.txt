add_subdirectory(fem)
add_subdirectory(dem)
