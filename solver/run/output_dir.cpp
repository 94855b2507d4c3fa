#include "solver/run/output_dir.hpp"

#include "shared/io/atomic_file.hpp"
#include "shared/io/h5.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "solver/run/checkpoint.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <string>
#include <sys/file.h>
#include <system_error>
#include <unistd.h>

namespace fdem {

namespace fs = std::filesystem;

namespace {

// The pid a lock file names, or "unknown".
std::string holder_of(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  std::string s = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s.empty() ? std::string("unknown") : s;
}

// The first line of a case's title, to tell cases apart in messages.
std::string title_of(const std::string& config) {
  const std::size_t at = config.find("title:");
  if (at == std::string::npos) return "untitled";
  const std::size_t end = config.find('\n', at);
  std::string t = config.substr(at + 6, end == std::string::npos ? end : end - at - 6);
  while (!t.empty() && t.front() == ' ') t.erase(t.begin());
  return t.empty() ? std::string("untitled") : t;
}

// How the case `theirs` differs from `ours`, for messages.
std::string described(const std::string& theirs, const std::string& ours) {
  const std::string t = title_of(theirs);
  return t == title_of(ours) ? cat("'", t, "' with other settings") : cat("'", t, "'");
}

} // namespace

OutputLock::OutputLock(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw_input("cannot create output directory ", dir.string(), ": ", ec.message());
  if (!fs::is_directory(dir, ec))
    throw_input("cannot use ", dir.string(), " as output directory: a file of that name is there");
  const fs::path lock = dir / ".lock";
  fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw_input("cannot write into output directory ", dir.string(), ": ", std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    const std::string holder = holder_of(fd_);
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw_input("output directory ", dir.string(), " is in use by another solver run (pid ",
                  holder, "); wait for it to end or choose another output directory");
    throw_input("cannot lock output directory ", dir.string(), ": ", std::strerror(err));
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) < 0)
    log::warn("cannot write the pid into ", lock.string(), ": ", std::strerror(errno));
  for (const char* name :
       {"results.h5", "results.xdmf", "summary.json", "checkpoint.h5", "last_good.h5"}) {
    const int removed = remove_stale_temporaries(dir / name);
    if (removed > 0)
      log::info("removed ", removed, " temporary file(s) of ", name,
                " left by a run that was killed");
  }
}

OutputLock::~OutputLock() {
  if (fd_ >= 0) ::close(fd_); // releases the lock
}

void clear_stale_checkpoints(const fs::path& dir, const std::string& config, bool overwrite) {
  for (const char* name : {"checkpoint.h5", "last_good.h5"}) {
    const fs::path file = dir / name;
    std::error_code ec;
    if (!fs::exists(file, ec)) continue;
    std::string theirs, why;
    try {
      theirs = read_checkpoint_header(file).config;
    } catch (const InputError& e) {
      why = e.what();
    }
    if (theirs != config && !overwrite)
      throw_input(file.string(),
                  why.empty()
                      ? cat(" is the checkpoint of another case (", described(theirs, config), ")")
                      : cat(" cannot be read (", why, ")"),
                  ": a run here would leave it beside results it does not belong to, and "
                  "`solver resume` would replace them; choose another output directory, or "
                  "pass --overwrite to remove it");
    fs::remove(file, ec);
    if (ec) throw_input("cannot remove ", file.string(), ": ", ec.message());
    log::info("removed ", file.string(),
              theirs == config ? " (of an earlier run of this case)" : " (--overwrite)");
  }
}

void check_results_belong(const fs::path& dir, const fs::path& checkpoint,
                          const std::string& config, bool overwrite) {
  const fs::path results = dir / "results.h5";
  std::error_code ec;
  if (overwrite || !fs::exists(results, ec)) return;
  std::string theirs, why;
  try {
    const h5::File f = h5::File::open_read(results);
    theirs = f.read_attribute_string("/", "config");
  } catch (const InputError& e) {
    why = e.what();
  }
  if (theirs == config) return;
  throw_input(results.string(),
              why.empty() ? cat(" holds the results of another case (", described(theirs, config),
                                ") than ", checkpoint.string())
                          : cat(" cannot be read (", why, ")"),
              ": resuming would replace them; resume into another directory, or pass "
              "--overwrite");
}

} // namespace fdem
