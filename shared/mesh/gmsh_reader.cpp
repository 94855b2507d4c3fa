#include "shared/mesh/gmsh_reader.hpp"

#include "shared/util/error.hpp"
#include "shared/util/input_file.hpp"

#include <fcntl.h>
#include <gmsh.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace fdem {

namespace {

constexpr int kGmshTet4 = 4;
constexpr int kGmshHex8 = 5;

std::mutex& gmsh_mutex() {
  static std::mutex m;
  return m;
}

// One Gmsh session per read. A fresh session also undoes the state Gmsh keeps
// after a failed read (it stays "busy" and ignores later calls).
class GmshSession {
public:
  GmshSession() {
    gmsh::initialize(0, nullptr, /*readConfigFiles=*/false);
    gmsh::option::setNumber("General.Terminal", 0);
    gmsh::option::setNumber("General.AbortOnError", 2); // errors throw instead of printing
  }
  ~GmshSession() {
    try {
      gmsh::finalize();
    } catch (...) { // nothing sensible to do while unwinding
    }
  }
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string trim(std::string s) {
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
  s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
  return s;
}

// Gmsh reads anything it does not recognise as a .geo script (which can run
// commands), so the file must prove to be a mesh before Gmsh sees it.
void check_msh_header(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::error_code ec;
  require_regular_file(file, "mesh file");
  if (lower(file.extension().string()) != ".msh")
    throw_input(name, ": not a Gmsh mesh file (allowed: the extension .msh)");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw_input(name, ": cannot open the file for reading");
  std::string first, second;
  std::getline(in, first);
  std::getline(in, second);
  if (trim(first) != "$MeshFormat")
    throw_input(name, ": not a Gmsh .msh file (line 1 must be $MeshFormat)");
  const std::string version = trim(second).substr(0, trim(second).find(' '));
  if (version.empty() || (version[0] != '2' && version[0] != '4') ||
      (version.size() > 1 && version[1] != '.'))
    throw_input(name, ": line 2: unsupported .msh format version \"", version,
                "\" (allowed: 2.x and 4.x)");
}

std::string element_type_name(int type) {
  std::string name;
  int dim = 0, order = 0, num_nodes = 0, num_primary = 0;
  std::vector<double> local;
  try {
    gmsh::model::mesh::getElementProperties(type, name, dim, order, num_nodes, local, num_primary);
  } catch (...) {
    name = "unknown";
  }
  return name;
}

// ---- what Gmsh gives us, extracted in a child process ----------------------
//
// Gmsh 4.8's .msh parsers trust the file: a malformed element line can make
// them dereference garbage (found by fuzzing: a SIGSEGV in
// MElementFactory::create), and they leak on error paths. A crash there must
// not take the program down, so Gmsh runs in a forked child that only copies
// out what it read; the parent turns that into a VolumeMesh and checks it. A
// crash, a hang past the deadline or an out-of-memory kill of the child is an
// InputError naming the file.

struct GmshGroup {
  int dim = 0, tag = 0;
  std::string name;
  std::vector<std::size_t> members; // element tags (dim 3) or node tags
};

struct GmshModel {
  std::vector<int> types; // of the 3D elements
  std::vector<std::string> type_names;
  std::vector<std::vector<std::size_t>> element_tags, element_nodes;
  std::vector<std::size_t> node_tags;
  std::vector<double> coords; // 3 per node tag
  std::vector<GmshGroup> groups;
};

GmshModel extract_open_model() {
  GmshModel m;
  gmsh::model::mesh::getElements(m.types, m.element_tags, m.element_nodes, 3, -1);
  for (const int type : m.types) m.type_names.push_back(element_type_name(type));
  std::vector<double> parametric;
  gmsh::model::mesh::getNodes(m.node_tags, m.coords, parametric, -1, -1, false, false);
  gmsh::vectorpair groups;
  gmsh::model::getPhysicalGroups(groups, -1);
  for (const auto& [dim, tag] : groups) {
    GmshGroup g;
    g.dim = dim;
    g.tag = tag;
    gmsh::model::getPhysicalName(dim, tag, g.name);
    if (dim == 3) {
      std::vector<int> entities;
      gmsh::model::getEntitiesForPhysicalGroup(dim, tag, entities);
      for (int entity : entities) {
        std::vector<int> etypes;
        std::vector<std::vector<std::size_t>> etags, enodes;
        gmsh::model::mesh::getElements(etypes, etags, enodes, 3, entity);
        for (const auto& list : etags) g.members.insert(g.members.end(), list.begin(), list.end());
      }
    } else {
      std::vector<double> node_coord;
      gmsh::model::mesh::getNodesForPhysicalGroup(dim, tag, g.members, node_coord);
    }
    m.groups.push_back(std::move(g));
  }
  return m;
}

// A flat byte encoding of GmshModel for the pipe (same process image on both
// ends: native sizes and byte order).
class Encoder {
public:
  void u64(std::uint64_t v) { raw(&v, sizeof v); }
  void text(const std::string& s) {
    u64(s.size());
    raw(s.data(), s.size());
  }
  template <class T>
  void array(const std::vector<T>& v) {
    u64(v.size());
    raw(v.data(), v.size() * sizeof(T));
  }
  std::string bytes;

private:
  void raw(const void* p, std::size_t n) {
    if (n > 0) bytes.append(static_cast<const char*>(p), n);
  }
};

class Decoder {
public:
  explicit Decoder(std::string_view bytes) : rest_(bytes) {}
  std::uint64_t u64() {
    std::uint64_t v = 0;
    raw(&v, sizeof v);
    return v;
  }
  std::string text() {
    const std::uint64_t n = count(1);
    std::string s(n, '\0');
    raw(s.data(), n);
    return s;
  }
  template <class T>
  std::vector<T> array() {
    const std::uint64_t n = count(sizeof(T));
    std::vector<T> v(n);
    raw(v.data(), n * sizeof(T));
    return v;
  }
  bool done() const { return rest_.empty(); }

private:
  // A count whose data must still be in the buffer.
  std::uint64_t count(std::size_t item) {
    const std::uint64_t n = u64();
    if (n > rest_.size() / item) throw std::length_error("truncated");
    return n;
  }
  void raw(void* p, std::size_t n) {
    if (n > rest_.size()) throw std::length_error("truncated");
    if (n == 0) return; // p may be an empty vector's null data()
    std::memcpy(p, rest_.data(), n);
    rest_.remove_prefix(n);
  }
  std::string_view rest_;
};

std::string encode(const GmshModel& m) {
  Encoder e;
  e.array(m.types);
  e.u64(m.type_names.size());
  for (const auto& n : m.type_names) e.text(n);
  e.u64(m.element_tags.size());
  for (std::size_t i = 0; i < m.element_tags.size(); ++i) {
    e.array(m.element_tags[i]);
    e.array(m.element_nodes[i]);
  }
  e.array(m.node_tags);
  e.array(m.coords);
  e.u64(m.groups.size());
  for (const auto& g : m.groups) {
    e.u64(static_cast<std::uint64_t>(static_cast<std::int64_t>(g.dim)));
    e.u64(static_cast<std::uint64_t>(static_cast<std::int64_t>(g.tag)));
    e.text(g.name);
    e.array(g.members);
  }
  return std::move(e.bytes);
}

GmshModel decode(std::string_view bytes) {
  Decoder d(bytes);
  GmshModel m;
  m.types = d.array<int>();
  const std::uint64_t names = d.u64();
  for (std::uint64_t i = 0; i < names && i <= m.types.size(); ++i) m.type_names.push_back(d.text());
  const std::uint64_t lists = d.u64();
  for (std::uint64_t i = 0; i < lists && i <= m.types.size(); ++i) {
    m.element_tags.push_back(d.array<std::size_t>());
    m.element_nodes.push_back(d.array<std::size_t>());
  }
  m.node_tags = d.array<std::size_t>();
  m.coords = d.array<double>();
  const std::uint64_t groups = d.u64();
  for (std::uint64_t i = 0; i < groups; ++i) {
    GmshGroup g;
    g.dim = static_cast<int>(static_cast<std::int64_t>(d.u64()));
    g.tag = static_cast<int>(static_cast<std::int64_t>(d.u64()));
    g.name = d.text();
    g.members = d.array<std::size_t>();
    m.groups.push_back(std::move(g));
  }
  if (!d.done() || m.type_names.size() != m.types.size() ||
      m.element_tags.size() != m.types.size() || m.coords.size() != 3 * m.node_tags.size())
    throw std::length_error("inconsistent");
  return m;
}

void write_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return; // the parent reports the short message
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

// The child's side: 'M' and the model, or 'E' and Gmsh's message. Never
// returns.
[[noreturn]] void child_read(const std::string& name, int fd) {
  // Whatever a crash prints (a sanitizer report) is the parent's to summarise.
  if (const int null = ::open("/dev/null", O_WRONLY); null >= 0) {
    ::dup2(null, STDOUT_FILENO);
    ::dup2(null, STDERR_FILENO);
    ::close(null);
  }
  std::string reply;
  try {
    GmshSession session;
    gmsh::open(name);
    reply = "M" + encode(extract_open_model());
  } catch (const std::string& message) { // how Gmsh 4.8 reports errors
    reply = "E" + message;
  } catch (const std::exception& e) {
    reply = "E" + std::string(e.what());
  } catch (...) {
    reply = "Eunknown error";
  }
  write_all(fd, reply);
  ::close(fd);
  _exit(0); // no atexit handlers, no stream flushes: they belong to the parent
}

// How long Gmsh may take: generous for real meshes (Gmsh reads millions of
// elements a second), finite for a file that makes it loop.
double read_deadline_seconds(const std::filesystem::path& file) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(file, ec);
  return 60.0 + (ec ? 0.0 : 2.0 * static_cast<double>(bytes) / 1e6);
}

GmshModel read_in_child(const std::string& name, double deadline_seconds) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw_runtime(name, ": cannot create a pipe for Gmsh");
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw_runtime(name, ": cannot fork a process for Gmsh");
  }
  if (pid == 0) {
    ::close(fds[0]);
    child_read(name, fds[1]);
  }
  ::close(fds[1]);
  std::string reply;
  bool timed_out = false;
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(deadline_seconds));
  char buffer[1 << 16];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          until - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break; // end of file: the child is done (or dead)
    reply.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out)
    throw_input(name, ": Gmsh did not finish reading it within ", deadline_seconds,
                " s (a malformed file can make it loop)");
  if (WIFSIGNALED(status))
    throw_input(name, ": Gmsh crashed reading it (signal ", WTERMSIG(status), ", ",
                ::strsignal(WTERMSIG(status)),
                WTERMSIG(status) == SIGKILL ? "; out of memory?" : "", "): the file is malformed");
  if (reply.empty() || (reply[0] != 'M' && reply[0] != 'E'))
    throw_input(name, ": Gmsh stopped reading it without a result (exit status ",
                WIFEXITED(status) ? WEXITSTATUS(status) : -1, ")");
  if (reply[0] == 'E') {
    std::string message = reply.substr(1);
    std::replace(message.begin(), message.end(), '\n', ' '); // one line
    throw_input(name, ": Gmsh cannot read it: ", message);
  }
  try {
    return decode(std::string_view(reply).substr(1));
  } catch (const std::exception&) {
    throw_runtime(name, ": the Gmsh reader process returned an incomplete model");
  }
}

// ---- the mesh, from what Gmsh gave ------------------------------------------

VolumeMesh to_volume_mesh(const GmshModel& g, const std::string& name) {
  if (g.types.empty())
    throw_input(name, ": no 3D elements (allowed: linear hexahedra or linear tetrahedra)");
  if (g.types.size() > 1 || (g.types[0] != kGmshHex8 && g.types[0] != kGmshTet4)) {
    std::string found;
    for (std::size_t i = 0; i < g.types.size(); ++i)
      found += cat(i ? ", " : "", g.element_tags[i].size(), " × ", g.type_names[i], " (Gmsh type ",
                   g.types[i], ")");
    throw_input(name, ": 3D elements found: ", found,
                "; allowed: only linear hexahedra (type 5) or only linear tetrahedra (type 4)");
  }

  VolumeMesh mesh;
  mesh.type = g.types[0] == kGmshHex8 ? ElementType::H8 : ElementType::T4;
  const int npe = nodes_per_element(mesh.type);
  const std::vector<std::size_t>& tags = g.element_tags[0];
  const std::vector<std::size_t>& conn = g.element_nodes[0];
  if (conn.size() != tags.size() * static_cast<std::size_t>(npe))
    throw_input(name, ": Gmsh returned ", conn.size(), " element nodes for ", tags.size(),
                " elements of ", npe, " nodes");
  const auto ne = static_cast<Index>(tags.size());

  std::vector<std::size_t> used(conn);
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  std::unordered_map<std::size_t, Index> node_index;
  node_index.reserve(used.size());
  for (std::size_t i = 0; i < used.size(); ++i) node_index.emplace(used[i], static_cast<Index>(i));

  mesh.nodes.resize(static_cast<Index>(used.size()), 3);
  std::vector<char> have(used.size(), 0);
  for (std::size_t i = 0; i < g.node_tags.size(); ++i) {
    const auto it = node_index.find(g.node_tags[i]);
    if (it == node_index.end()) continue;
    mesh.nodes.row(it->second) << g.coords[3 * i], g.coords[3 * i + 1], g.coords[3 * i + 2];
    have[static_cast<std::size_t>(it->second)] = 1;
  }
  for (std::size_t i = 0; i < used.size(); ++i)
    if (!have[i]) throw_input(name, ": node ", used[i], " is used by an element but not defined");

  mesh.elements.resize(ne, npe);
  std::unordered_map<std::size_t, Index> element_index;
  element_index.reserve(tags.size());
  for (Index e = 0; e < ne; ++e) {
    element_index.emplace(tags[static_cast<std::size_t>(e)], e);
    for (int a = 0; a < npe; ++a)
      mesh.elements(e, a) = node_index.at(conn[static_cast<std::size_t>(e * npe + a)]);
  }
  for (Index e = 0; e < ne; ++e)
    if (element_volume(mesh, e) <= 0.0)
      throw_input(name, ": element with Gmsh tag ", tags[static_cast<std::size_t>(e)],
                  " is inverted (volume ", element_volume(mesh, e), " ≤ 0)");

  for (const GmshGroup& group : g.groups) {
    const std::string label = group.name.empty() ? cat("physical_", group.tag) : group.name;
    const auto& index = group.dim == 3 ? element_index : node_index;
    auto& ids = group.dim == 3 ? mesh.element_groups[label] : mesh.node_groups[label];
    for (std::size_t t : group.members)
      if (const auto it = index.find(t); it != index.end()) ids.push_back(it->second);
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  }
  check_mesh(mesh, name);
  return mesh;
}

} // namespace

VolumeMesh read_gmsh(const std::filesystem::path& file) {
  const std::string name = file.string();
  check_msh_header(file);
  std::lock_guard<std::mutex> lock(gmsh_mutex());
  return to_volume_mesh(read_in_child(name, read_deadline_seconds(file)), name);
}

} // namespace fdem
