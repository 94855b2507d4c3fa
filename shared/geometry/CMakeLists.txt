fdem_add_library(fdem_geometry SOURCES types.cpp DEPS Eigen3::Eigen)
