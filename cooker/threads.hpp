#pragma once
// The cooker's thread choice is the shared one (shared/util/threads.hpp).
#include "shared/util/threads.hpp"

namespace fdem::cooker {
using fdem::idle_cores;
using fdem::threads_for;
} // namespace fdem::cooker
