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

} // namespace fdem
