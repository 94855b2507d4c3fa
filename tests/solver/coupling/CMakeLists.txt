fdem_add_test(test_coupling
  SOURCES test_face_projection.cpp test_coupled_bar_block.cpp
  DEPS fdem_coupling fdem_remesh fdem_io)
