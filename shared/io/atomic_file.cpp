#include "shared/io/atomic_file.hpp"

#include "shared/util/error.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <system_error>
#include <unistd.h>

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

void write_atomically(const fs::path& target,
                      const std::function<void(const fs::path& tmp)>& write) {
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw_input("cannot write ", target.string(), ": directory ", dir.string(), " does not exist");
  if (fs::is_directory(target, ec))
    throw_input("cannot write ", target.string(), ": it is a directory");

  const fs::path tmp = temporary_path_for(target);
  fs::remove(tmp, ec); // a leftover from a crashed run of a process with our pid
  try {
    write(tmp);
    if (!fs::is_regular_file(tmp, ec))
      throw_runtime("writing ", target.string(), ": the writer did not create ", tmp.string());
    sync_path(tmp, false);
    if (std::rename(tmp.c_str(), target.c_str()) != 0)
      throw_runtime("cannot rename ", tmp.string(), " to ", target.string(), ": ",
                    std::strerror(errno));
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  sync_path(dir, true);
}

void write_text_atomically(const fs::path& target, std::string_view text) {
  write_atomically(target, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw_runtime("cannot create ", tmp.string(), ": ", std::strerror(errno));
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();
    if (!out) throw_runtime("cannot write ", tmp.string(), " (disk full?)");
  });
}

} // namespace fdem
