# bench_wave_reflection: reflection coefficient of a tone burst at the FE–DE interface for
# wavelength / particle diameter 20, 10, 6, both coupling variants (docs/coupling.md).
fdem_add_program(bench_wave_reflection SOURCES wave_reflection.cpp
  DEPS fdem_coupling fdem_remesh fdem_io OpenMP::OpenMP_CXX)
target_compile_definitions(bench_wave_reflection PRIVATE FDEM_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
