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
#include <span>
#include <string_view>

namespace fdem {

// <file>.tmp-<pid>
std::filesystem::path temporary_path_for(const std::filesystem::path& target);

// `write` must create the file at the path it is given (and close it before it
// returns). InputError if the target's directory does not exist; RuntimeError
// if the writer creates nothing or the file system refuses.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& tmp)>& write);

// A text file written in place (a temporary's writer); RuntimeError with the reason
// (errno) when the file system refuses it.
void write_text_file(const std::filesystem::path& file, std::string_view text);

// Text files (XDMF, JSON) through write_atomically.
void write_text_atomically(const std::filesystem::path& target, std::string_view text);

// Files that belong together (results.h5 with its .xdmf and summary.json): every
// temporary is written and synced first, and only when all are complete are they renamed
// over their targets, in the order given. A writer that throws (a full disk) leaves every
// target as it was and no temporary behind.
struct AtomicWrite {
  std::filesystem::path target;
  std::function<void(const std::filesystem::path& tmp)> write;
};
void write_atomically_together(std::span<const AtomicWrite> files);

// Before long work whose result goes to `target`: InputError with the system's reason
// (no such directory, not a directory, permission denied, file name too long) unless a
// temporary beside it can be created. Nothing is left behind.
void check_writable(const std::filesystem::path& target);

// Removes the temporaries of `target` (<file>.tmp-<pid>) left by processes that no longer
// run (killed mid-write); those of live processes are theirs. Returns how many it removed.
int remove_stale_temporaries(const std::filesystem::path& target);

} // namespace fdem
