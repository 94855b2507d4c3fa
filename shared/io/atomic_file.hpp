#pragma once
// Atomic file writes: a reader sees either the old file or the
// complete new one, never half a file, even if the writer throws or the
// machine stops mid-write.
//
// The content goes to <file>.tmp-<pid> beside the target (same directory, so
// the rename cannot cross file systems), is fsync'ed, then renamed over the
// target, and the directory is fsync'ed so the rename itself is durable. If the
// writer throws, the temporary is removed, the old target is left untouched
// and the exception propagates.

#include <filesystem>
#include <functional>
#include <string_view>

namespace fdem {

// <file>.tmp-<pid>
std::filesystem::path temporary_path_for(const std::filesystem::path& target);

// `write` must create the file at the path it is given (and close it before it
// returns). InputError if the target's directory does not exist; RuntimeError
// if the writer creates nothing or the file system refuses.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& tmp)>& write);

// Text files (XDMF, JSON) through write_atomically.
void write_text_atomically(const std::filesystem::path& target, std::string_view text);

} // namespace fdem
