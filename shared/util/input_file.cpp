#include "shared/util/input_file.hpp"

#include "shared/util/error.hpp"

#include <cerrno>
#include <cstring>
#include <sys/stat.h>

namespace fdem {

namespace {

const char* kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

} // namespace

void require_regular_file(const std::filesystem::path& file, std::string_view what) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) {
    const int err = errno;
    if (err == ENOENT) throw_input(file.string(), ": no such file (the ", what, ")");
    throw_input(file.string(), ": cannot use it as the ", what, " (", std::strerror(err), ")");
  }
  if (!S_ISREG(st.st_mode))
    throw_input(file.string(), ": is ", kind_of(st.st_mode), " (the ", what,
                " must be a regular file)");
}

bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  struct stat sa {
  }, sb{};
  if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

} // namespace fdem
