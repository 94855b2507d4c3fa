#include "solver/run/checkpoint.hpp"

#include "shared/io/atomic_file.hpp"
#include "shared/io/h5.hpp"
#include "shared/util/error.hpp"
#include "solver/output/results_writer.hpp"

#include <csignal>
#include <cstdlib>

namespace fdem {

namespace {

namespace fs = std::filesystem;

constexpr const char* format_name = "fdem checkpoint";
// 2: checksums (Fletcher32 on every dataset, sealed attributes; see checkpoint.hpp).
constexpr std::int64_t format_version = 2;

// The test hook of the header: kill during the n-th checkpoint write.
bool kill_now(std::int64_t written) {
  static const char* env = std::getenv("FDEM_TEST_KILL_IN_CHECKPOINT");
  return env && std::atoll(env) == written + 1;
}

void walk(const h5::File& f, const std::string& group, const std::string& prefix,
          StateArchive& out) {
  for (const std::string& child : f.children(group)) {
    const std::string path = group + "/" + child;
    const std::string name = prefix + child;
    if (f.is_group(path)) {
      walk(f, path, name + "/", out);
      continue;
    }
    StateArchive::Entry e;
    const h5::ElementType t = f.element_type(path);
    const bool scalar =
        f.has_attribute(path, "scalar") && f.read_attribute_int64(path, "scalar") == 1;
    const std::vector<Index> shape = f.shape(path);
    if (shape.size() != 1) throw_input(f.path().string(), ": ", path, " is not 1-D");
    if (!scalar) {
      for (double d : f.read_attribute_doubles(path, "shape")) {
        if (!(d >= 0) || d != static_cast<double>(static_cast<Index>(d)))
          throw_input(f.path().string(), ": ", path, " has a bad shape attribute");
        e.shape.push_back(static_cast<Index>(d));
      }
    } else if (shape[0] != 1) {
      throw_input(f.path().string(), ": scalar ", path, " holds ", shape[0], " values");
    }
    if (t.element_class == h5::ElementClass::floating && t.bytes == 8) {
      e.kind = StateArchive::Kind::f64;
      const std::vector<double> v = f.read_vector<double>(path);
      e.bytes.resize(v.size() * sizeof(double));
      if (!v.empty()) std::memcpy(e.bytes.data(), v.data(), e.bytes.size());
    } else if (t.element_class == h5::ElementClass::integer && t.bytes == 8 && t.is_signed) {
      e.kind = StateArchive::Kind::i64;
      const std::vector<std::int64_t> v = f.read_vector<std::int64_t>(path);
      e.bytes.resize(v.size() * sizeof(std::int64_t));
      if (!v.empty()) std::memcpy(e.bytes.data(), v.data(), e.bytes.size());
    } else if (t.element_class == h5::ElementClass::integer && t.bytes == 1 && !t.is_signed) {
      e.kind = StateArchive::Kind::u8;
      const std::vector<std::uint8_t> v = f.read_vector<std::uint8_t>(path);
      e.bytes.assign(v.begin(), v.end());
    } else {
      throw_input(f.path().string(), ": ", path, " is of a type a checkpoint does not hold");
    }
    if (e.count() != shape[0])
      throw_input(f.path().string(), ": ", path, " holds ", shape[0], " values for its shape");
    out.insert(name, std::move(e));
  }
}

} // namespace

fs::path checkpoint_path(const fs::path& out_dir) {
  return out_dir / "checkpoint.h5";
}

void write_archive(h5::File& f, const std::string& group, const StateArchive& archive) {
  f.create_group(group);
  for (const auto& [name, e] : archive.entries()) {
    const std::string path = group + "/" + name;
    const auto n = static_cast<std::size_t>(e.count());
    switch (e.kind) {
    case StateArchive::Kind::f64:
      f.write(path, std::span<const double>(reinterpret_cast<const double*>(e.bytes.data()), n));
      break;
    case StateArchive::Kind::i64:
      f.write(path, std::span<const std::int64_t>(
                        reinterpret_cast<const std::int64_t*>(e.bytes.data()), n));
      break;
    case StateArchive::Kind::u8:
      f.write(path, std::span<const std::uint8_t>(e.bytes.data(), n));
      break;
    }
    if (e.shape.empty()) {
      f.write_attribute(path, "scalar", std::int64_t{1});
    } else {
      std::vector<double> shape(e.shape.begin(), e.shape.end());
      f.write_attribute(path, "shape", std::span<const double>(shape));
    }
  }
}

StateArchive read_archive(const h5::File& f, const std::string& group) {
  StateArchive out;
  if (!f.is_group(group)) throw_input(f.path().string(), ": no ", group, " group");
  walk(f, group, "", out);
  return out;
}

void write_checkpoint(const fs::path& file, const CheckpointHeader& h, const StateArchive& state,
                      const ResultsWriter& writer) {
  static std::int64_t written = 0;
  write_atomically(file, [&](const fs::path& tmp) {
    h5::File f = h5::File::create(tmp);
    f.write_attribute("/", "format", format_name);
    f.write_attribute("/", "format_version", format_version);
    f.write_attribute("/", "version", h.version);
    f.write_attribute("/", "config", h.config);
    f.write_attribute("/", "case_dir", h.case_dir);
    f.write_attribute("/", "seed", h.seed);
    f.write_attribute("/", "time", h.time);
    f.write_attribute("/", "step", static_cast<std::int64_t>(h.step));
    write_archive(f, "/state", state);
    if (kill_now(written)) {
      f.flush();
      std::raise(SIGKILL);
    }
    writer.copy_frames(f, "/frames");
    // Last, so that the seals cover every attribute written above.
    f.seal_tree("/");
    f.close();
  });
  ++written;
}

namespace {

// The header, believed only once the attributes of / pass their checksum: a damaged
// format or version would otherwise be reported as another file type. A checkpoint of
// format 1 has no seal and is refused by its version.
CheckpointHeader header_of(h5::File& f) {
  const fs::path& file = f.path();
  const bool sealed = f.verify_attributes("/");
  if (!f.has_attribute("/", "format") || f.read_attribute_string("/", "format") != format_name)
    throw_input(file.string(), ": not an fdem checkpoint");
  if (f.read_attribute_int64("/", "format_version") != format_version)
    throw_input(file.string(), ": checkpoint format version ",
                f.read_attribute_int64("/", "format_version"), " (this solver reads ",
                format_version, ")");
  if (!sealed)
    throw_input(file.string(), ": the attributes of / carry no checksum, though a checkpoint of "
                               "this format has one (the file was changed after it was written)");
  CheckpointHeader h;
  h.version = f.read_attribute_string("/", "version");
  h.config = f.read_attribute_string("/", "config");
  h.case_dir = f.read_attribute_string("/", "case_dir");
  h.seed = f.read_attribute_uint64("/", "seed");
  h.time = f.read_attribute_double("/", "time");
  h.step = f.read_attribute_int64("/", "step");
  return h;
}

void require_checkpoint(const fs::path& file) {
  if (!fs::exists(file))
    throw_input("no checkpoint ", file.string(), " (a run writes one with --checkpoint-every T)");
}

} // namespace

CheckpointHeader read_checkpoint_header(const fs::path& file) {
  require_checkpoint(file);
  h5::File f = h5::File::open_read(file);
  return header_of(f);
}

Checkpoint read_checkpoint(const fs::path& file) {
  require_checkpoint(file);
  Checkpoint c;
  c.file = std::make_shared<h5::File>(h5::File::open_read(file));
  h5::File& f = *c.file;
  c.header = header_of(f);
  f.require_checksums();
  // The state is read whole below (each dataset's checksum checked as it is read); the
  // frames are only copied into results.h5 by the resumed run, raw, so they are read
  // here once for their checksums to be checked.
  f.verify_tree("/state", false);
  if (!f.is_group("/frames")) throw_input(file.string(), ": no /frames group");
  f.verify_tree("/frames", true);
  c.state = read_archive(f, "/state");
  return c;
}

} // namespace fdem
