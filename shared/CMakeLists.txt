# The library every program links. One static library per concept folder;
# fdem_shared bundles them.
add_subdirectory(geometry)
add_subdirectory(util)
add_subdirectory(config)
add_subdirectory(mesh)
add_subdirectory(io)
add_subdirectory(dem)

add_library(fdem_shared INTERFACE)
target_link_libraries(fdem_shared INTERFACE fdem_geometry fdem_util fdem_config fdem_mesh fdem_io fdem_beam)
