#include "shared/util/main_guard.hpp"

#include "shared/util/error.hpp"

#include <H5Cpp.h>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <new>

namespace fdem {

namespace {

std::atomic<bool> skip_exit_handlers{false};

int guarded(std::string_view program, int argc, char** argv,
            const std::function<int(int, char**)>& body) {
  try {
    return body(argc, argv);
  } catch (const InputError& e) {
    std::cerr << program << ": error: " << e.what() << '\n';
    return exit_bad_input;
  } catch (const Interrupted& e) {
    std::cerr << program << ": stopped: " << e.what() << '\n';
    return 128 + e.signal();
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

} // namespace

void keep_from_exit_handlers() {
  skip_exit_handlers = true;
}

int run_main(std::string_view program, int argc, char** argv,
             const std::function<int(int, char**)>& body) {
  // Past a file-size limit (ulimit -f) a write then fails with EFBIG, which every writer
  // reports, instead of the signal killing the process mid-write.
  std::signal(SIGXFSZ, SIG_IGN);
  const int code = guarded(program, argc, argv, body);
  if (skip_exit_handlers) {
    std::cout.flush();
    std::cerr.flush();
    std::fflush(nullptr);
    std::_Exit(code);
  }
  return code;
}

} // namespace fdem
