#include "shared/mesh/gmsh_reader.hpp"

#include "shared/util/error.hpp"

#include <gmsh.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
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
  if (!std::filesystem::is_regular_file(file, ec)) throw_input(name, ": no such file");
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

VolumeMesh read_open_model(const std::string& name) {
  std::vector<int> types;
  std::vector<std::vector<std::size_t>> element_tags, element_nodes;
  gmsh::model::mesh::getElements(types, element_tags, element_nodes, 3, -1);
  if (types.empty())
    throw_input(name, ": no 3D elements (allowed: linear hexahedra or linear tetrahedra)");
  if (types.size() > 1 || (types[0] != kGmshHex8 && types[0] != kGmshTet4)) {
    std::string found;
    for (std::size_t i = 0; i < types.size(); ++i)
      found += cat(i ? ", " : "", element_tags[i].size(), " × ", element_type_name(types[i]),
                   " (Gmsh type ", types[i], ")");
    throw_input(name, ": 3D elements found: ", found,
                "; allowed: only linear hexahedra (type 5) or only linear tetrahedra (type 4)");
  }

  VolumeMesh mesh;
  mesh.type = types[0] == kGmshHex8 ? ElementType::H8 : ElementType::T4;
  const int npe = nodes_per_element(mesh.type);
  const std::vector<std::size_t>& tags = element_tags[0];
  const std::vector<std::size_t>& conn = element_nodes[0];
  const auto ne = static_cast<Index>(tags.size());

  std::vector<std::size_t> used(conn);
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  std::unordered_map<std::size_t, Index> node_index;
  node_index.reserve(used.size());
  for (std::size_t i = 0; i < used.size(); ++i) node_index.emplace(used[i], static_cast<Index>(i));

  std::vector<std::size_t> all_tags;
  std::vector<double> coord, parametric;
  gmsh::model::mesh::getNodes(all_tags, coord, parametric, -1, -1, false, false);
  mesh.nodes.resize(static_cast<Index>(used.size()), 3);
  std::vector<char> have(used.size(), 0);
  for (std::size_t i = 0; i < all_tags.size(); ++i) {
    const auto it = node_index.find(all_tags[i]);
    if (it == node_index.end()) continue;
    mesh.nodes.row(it->second) << coord[3 * i], coord[3 * i + 1], coord[3 * i + 2];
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

  gmsh::vectorpair groups;
  gmsh::model::getPhysicalGroups(groups, -1);
  for (const auto& [dim, tag] : groups) {
    std::string group;
    gmsh::model::getPhysicalName(dim, tag, group);
    if (group.empty()) group = cat("physical_", tag);
    if (dim == 3) {
      auto& ids = mesh.element_groups[group];
      std::vector<int> entities;
      gmsh::model::getEntitiesForPhysicalGroup(dim, tag, entities);
      for (int entity : entities) {
        std::vector<int> etypes;
        std::vector<std::vector<std::size_t>> etags, enodes;
        gmsh::model::mesh::getElements(etypes, etags, enodes, 3, entity);
        for (const auto& list : etags)
          for (std::size_t t : list)
            if (const auto it = element_index.find(t); it != element_index.end())
              ids.push_back(it->second);
      }
      std::sort(ids.begin(), ids.end());
      ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    } else {
      auto& ids = mesh.node_groups[group];
      std::vector<std::size_t> node_tags;
      std::vector<double> node_coord;
      gmsh::model::mesh::getNodesForPhysicalGroup(dim, tag, node_tags, node_coord);
      for (std::size_t t : node_tags)
        if (const auto it = node_index.find(t); it != node_index.end()) ids.push_back(it->second);
      std::sort(ids.begin(), ids.end());
      ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    }
  }
  check_mesh(mesh, name);
  return mesh;
}

} // namespace

VolumeMesh read_gmsh(const std::filesystem::path& file) {
  const std::string name = file.string();
  check_msh_header(file);
  std::lock_guard<std::mutex> lock(gmsh_mutex());
  GmshSession session;
  try {
    gmsh::open(name);
    return read_open_model(name);
  } catch (const InputError&) {
    throw;
  } catch (const std::string& message) { // how Gmsh 4.8 reports errors
    throw_input(name, ": Gmsh cannot read it: ", message);
  } catch (const std::exception& e) {
    throw_input(name, ": Gmsh cannot read it: ", e.what());
  } catch (...) {
    throw_input(name, ": Gmsh cannot read it (unknown error)");
  }
}

} // namespace fdem
