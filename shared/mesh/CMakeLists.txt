# owned by the mesh work; sources added as they land
add_library(fdem_mesh INTERFACE)
target_link_libraries(fdem_mesh INTERFACE fdem_geometry fdem_util)
