#pragma once
// The toolchain version every output file records (DESIGN.md §3).
namespace fdem {
const char* version();
} // namespace fdem
