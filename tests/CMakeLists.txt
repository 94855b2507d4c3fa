add_subdirectory(shared)
