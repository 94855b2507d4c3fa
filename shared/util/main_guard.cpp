#include "shared/util/main_guard.hpp"

#include "shared/util/error.hpp"

#include <H5Cpp.h>
#include <exception>
#include <iostream>
#include <new>

namespace fdem {

int run_main(std::string_view program, int argc, char** argv,
             const std::function<int(int, char**)>& body) {
  try {
    return body(argc, argv);
  } catch (const InputError& e) {
    std::cerr << program << ": error: " << e.what() << '\n';
    return exit_bad_input;
  } catch (const RuntimeError& e) {
    std::cerr << program << ": failed: " << e.what() << '\n';
    return exit_runtime_failure;
  } catch (const std::bad_alloc&) {
    std::cerr << program << ": failed: out of memory\n";
    return exit_runtime_failure;
  } catch (const H5::Exception& e) {
    std::cerr << program << ": failed: HDF5: " << e.getDetailMsg() << '\n';
    return exit_runtime_failure;
  } catch (const std::exception& e) {
    std::cerr << program << ": failed: " << e.what() << '\n';
    return exit_runtime_failure;
  }
}

} // namespace fdem
