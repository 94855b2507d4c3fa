# owned by the config work; sources added as they land
add_library(fdem_config INTERFACE)
target_link_libraries(fdem_config INTERFACE fdem_geometry fdem_util)
