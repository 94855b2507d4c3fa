# beam kernel (DEM issue) lands here
add_library(fdem_beam INTERFACE)
target_link_libraries(fdem_beam INTERFACE fdem_geometry)
