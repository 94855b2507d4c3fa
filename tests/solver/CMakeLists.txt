add_subdirectory(common)
add_subdirectory(fem)
add_subdirectory(dem)
