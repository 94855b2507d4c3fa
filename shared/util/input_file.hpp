#pragma once
// Every path a user gives as input (case file, mesh, shell, packing, calibration cache,
// checkpoint) is checked to be a regular file before anything opens it: a directory
// would otherwise be read as empty text ("missing section 'mesh'"), /dev/zero read for
// ever and a FIFO block the open. The check follows symbolic links and never opens the
// file.

#include <filesystem>
#include <string_view>

namespace fdem {

// InputError "<file>: <what is wrong> (<what> must be a regular file)" unless `file`
// exists and is a regular file; `what` names the role, e.g. "case file", "mesh".
void require_regular_file(const std::filesystem::path& file, std::string_view what);

// True when `a` and `b` name the same existing file (hard links and symbolic links
// included), so that an output never replaces one of the inputs.
bool same_file(const std::filesystem::path& a, const std::filesystem::path& b);

} // namespace fdem
