fdem_add_test(test_cooker_geometry
  SOURCES test_radius_distribution.cpp test_shell_geometry.cpp test_shell_inside.cpp
  DEPS fdem_cooker)
fdem_add_test(test_cook SOURCES test_cook.cpp DEPS fdem_cooker)
fdem_add_test(test_cooker_cli SOURCES test_cooker_cli.cpp DEPS fdem_io)
target_compile_definitions(test_cooker_cli PRIVATE FDEM_COOKER_BIN="$<TARGET_FILE:cooker>")
add_dependencies(test_cooker_cli cooker)
fdem_add_test(test_resource_guard SOURCES test_resource_guard.cpp DEPS fdem_cooker fdem_mesh)
