# owned by the io work; sources added as they land
add_library(fdem_io INTERFACE)
target_link_libraries(fdem_io INTERFACE fdem_geometry fdem_util)
