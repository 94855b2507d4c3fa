#pragma once
// The toolchain version every output file records (attribute `version` of packing files,
// calibration cache entries and results.h5; `version` in summary.json).
namespace fdem {
const char* version();
} // namespace fdem
