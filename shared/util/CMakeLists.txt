fdem_add_library(fdem_util SOURCES main_guard.cpp version.cpp log.cpp progress.cpp memory_budget.cpp input_file.cpp
                 stop_request.cpp
                 DEPS hdf5::hdf5_cpp hdf5::hdf5)
target_compile_definitions(fdem_util PRIVATE FDEM_VERSION_STRING="${PROJECT_VERSION}")
