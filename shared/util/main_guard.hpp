#pragma once
// Every program's main is `return fdem::run_main("cooker", argc, argv, body);`:
// the body is a library call, this turns its exceptions into one line on stderr
// and the exit codes every program shares (0 ok, 1 runtime failure, 2 bad input).

#include <functional>
#include <string_view>

namespace fdem {

inline constexpr int exit_ok = 0;
inline constexpr int exit_runtime_failure = 1;
inline constexpr int exit_bad_input = 2;

int run_main(std::string_view program, int argc, char** argv,
             const std::function<int(int, char**)>& body);

// A library object that cannot be released safely (an HDF5 file whose write failed on a
// full disk: HDF5 1.10 may crash closing it, even in its own exit handler). run_main then
// ends the process with std::_Exit after flushing the standard streams, so no exit
// handler touches it; the operating system reclaims it.
void keep_from_exit_handlers();

} // namespace fdem
