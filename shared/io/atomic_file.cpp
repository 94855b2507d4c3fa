#include "shared/io/atomic_file.hpp"

#include "shared/util/error.hpp"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <string>
#include <system_error>
#include <unistd.h>
#include <vector>

namespace fdem {

namespace fs = std::filesystem;

namespace {

// fsync through a read-only descriptor: Linux flushes the file's dirty pages
// whatever the descriptor's access mode.
void sync_path(const fs::path& p, bool directory) {
  const int fd = ::open(p.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) throw_runtime("cannot open ", p.string(), " to sync it: ", std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // Some file systems (and /proc-like mounts) cannot sync directories; the
  // file's own data is what matters most.
  if (rc != 0 && !(directory && (err == EINVAL || err == EROFS)))
    throw_runtime("cannot sync ", p.string(), ": ", std::strerror(err));
}

} // namespace

fs::path temporary_path_for(const fs::path& target) {
  fs::path tmp = target;
  tmp += ".tmp-" + std::to_string(::getpid());
  return tmp;
}

void check_writable(const fs::path& target) {
  std::error_code ec;
  if (fs::is_directory(target, ec))
    throw_input("cannot write ", target.string(), ": it is a directory");
  const fs::path tmp = temporary_path_for(target);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    if (err == EEXIST) return; // our own temporary: the directory is writable
    throw_input("cannot write ", target.string(), ": ", std::strerror(err));
  }
  ::close(fd);
  fs::remove(tmp, ec);
}

int remove_stale_temporaries(const fs::path& target) {
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string prefix = target.filename().string() + ".tmp-";
  std::error_code ec;
  int removed = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(digits));
    // Our own pid's leftover is from an earlier process that had it; kill(pid, 0) fails
    // with ESRCH only when no process has that pid.
    if (pid != ::getpid() && !(::kill(pid, 0) != 0 && errno == ESRCH)) continue;
    std::error_code rm;
    if (fs::remove(e.path(), rm)) ++removed;
  }
  return removed;
}

namespace {

fs::path directory_of(const fs::path& target) {
  return target.has_parent_path() ? target.parent_path() : fs::path(".");
}

// The target's directory exists and the target is not one; stale temporaries removed.
void prepare_target(const fs::path& target) {
  const fs::path dir = directory_of(target);
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw_input("cannot write ", target.string(), ": directory ", dir.string(), " does not exist");
  if (fs::is_directory(target, ec))
    throw_input("cannot write ", target.string(), ": it is a directory");
  remove_stale_temporaries(target);
}

// Runs the writer on the target's temporary and syncs it; the temporary is removed if
// anything fails.
fs::path write_temporary(const fs::path& target,
                         const std::function<void(const fs::path& tmp)>& write) {
  const fs::path tmp = temporary_path_for(target);
  std::error_code ec;
  try {
    write(tmp);
    if (!fs::is_regular_file(tmp, ec))
      throw_runtime("writing ", target.string(), ": the writer did not create ", tmp.string());
    sync_path(tmp, false);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  return tmp;
}

void rename_over(const fs::path& tmp, const fs::path& target) {
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const int err = errno;
    std::error_code ec;
    fs::remove(tmp, ec);
    throw_runtime("cannot rename ", tmp.string(), " to ", target.string(), ": ",
                  std::strerror(err));
  }
}

} // namespace

void write_atomically(const fs::path& target,
                      const std::function<void(const fs::path& tmp)>& write) {
  prepare_target(target);
  rename_over(write_temporary(target, write), target);
  sync_path(directory_of(target), true);
}

void write_atomically_together(std::span<const AtomicWrite> files) {
  for (const AtomicWrite& f : files) prepare_target(f.target);
  std::vector<fs::path> written;
  try {
    for (const AtomicWrite& f : files) written.push_back(write_temporary(f.target, f.write));
  } catch (...) {
    std::error_code ec;
    for (const fs::path& tmp : written) fs::remove(tmp, ec);
    throw;
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    try {
      rename_over(written[i], files[i].target);
    } catch (...) {
      std::error_code ec;
      for (std::size_t j = i + 1; j < files.size(); ++j) fs::remove(written[j], ec);
      throw;
    }
  }
  for (const AtomicWrite& f : files) sync_path(directory_of(f.target), true);
}

void write_text_file(const fs::path& file, std::string_view text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw_runtime("cannot create ", file.string(), ": ", std::strerror(errno));
  errno = 0;
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) {
    const int err = errno; // of the write(2) that failed (ENOSPC, EDQUOT, EFBIG)
    throw_runtime("cannot write ", file.string(), ": ",
                  err != 0 ? std::strerror(err) : "the file system refused the data");
  }
}

void write_text_atomically(const fs::path& target, std::string_view text) {
  write_atomically(target, [&](const fs::path& tmp) { write_text_file(tmp, text); });
}

} // namespace fdem
