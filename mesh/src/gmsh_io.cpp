// Gmsh .msh files through the gmsh library (libgmsh, Debian's gmsh 4.8),
// built as the plugin libcoadapt_gmsh that coadapt_mesh loads on the first
// .msh file: libgmsh brings ≈ 90 shared libraries (OpenCASCADE, FLTK, X11),
// a tenth of a second that no other command should pay at start-up.
//
// The library keeps one global model, so every use goes through `Session`:
// it serialises access, initialises gmsh once (no terminal output, no
// configuration files) and clears the model before and after. gmsh reports
// errors by throwing std::string (or a std::exception); both become
// `InputError`s that name the file.
#include <fcntl.h>
#include <gmsh.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "gmsh_plugin.hpp"
#include "mesh_file_helpers.hpp"

// Present when a sanitizer runtime is linked (weak: null otherwise).
extern "C" void __sanitizer_set_death_callback(void (*callback)(void)) __attribute__((weak));

namespace coadapt {

namespace {

std::mutex gmsh_mutex;
bool gmsh_initialised = false;
bool gmsh_poisoned = false;  ///< a gmsh call failed: restart the library

class Session {
 public:
  Session() : lock_(gmsh_mutex) {
    bool& initialised = gmsh_initialised;
    if (!initialised) {
      gmsh::initialize(0, nullptr, false);
      gmsh::option::setNumber("General.Terminal", 0);
      gmsh::option::setNumber("General.Verbosity", 0);
      initialised = true;
    }
    gmsh::clear();
  }
  ~Session() {
    try {
      // After a failed read gmsh 4.8 reads no entities from later files
      // until it is restarted.
      if (gmsh_poisoned) {
        gmsh::finalize();
        gmsh_initialised = gmsh_poisoned = false;
      } else {
        gmsh::clear();
      }
    } catch (...) {
      gmsh_initialised = gmsh_poisoned = false;
    }
  }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

 private:
  std::lock_guard<std::mutex> lock_;
};

/// Runs `f`, turning gmsh's exceptions into an `InputError` naming `path`.
template <typename F>
void guarded(const std::string& path, const char* action, F&& f) {
  try {
    f();
  } catch (const Error&) {
    gmsh_poisoned = true;
    throw;
  } catch (const std::string& message) {
    gmsh_poisoned = true;
    throw InputError(detail::concat(path, ": gmsh cannot ", action, " the file: ", message));
  } catch (const std::exception& e) {
    gmsh_poisoned = true;
    throw InputError(detail::concat(path, ": gmsh cannot ", action, " the file: ", e.what()));
  }
}

/// One element block of the file: gmsh element type, entity, reference.
struct Block {
  int type = 0;
  int dim = 0;
  int entity = 0;
  int reference = 0;  ///< first physical tag of the entity, else (see callers)
  bool has_physical = false;
  std::string name;                   ///< gmsh's name of the element type
  std::vector<std::size_t> elements;  ///< element tags
  std::vector<std::size_t> nodes;     ///< node tags, nodes-per-element each
};

struct RawGmsh {
  std::map<std::size_t, Point3> nodes;  ///< tag -> coordinates
  std::vector<Block> blocks;
};

std::string element_name(int type);

/// Reads the file with gmsh in this process (see `read_raw`).
RawGmsh read_raw_here(const std::string& path) {
  RawGmsh raw;
  Session session;
  guarded(path, "read", [&] {
    gmsh::open(path);
    std::string error;
    gmsh::logger::getLastError(error);
    COADAPT_CHECK(error.empty(), path, ": gmsh cannot read the file: ", error);
    std::vector<std::size_t> tags;
    std::vector<double> coords, parametric;
    gmsh::model::mesh::getNodes(tags, coords, parametric, -1, -1, false, false);
    COADAPT_CHECK(coords.size() == 3 * tags.size(), path, ": gmsh returned ", coords.size(),
                  " coordinates for ", tags.size(), " nodes");
    for (std::size_t i = 0; i < tags.size(); ++i) {
      const Point3 p{coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]};
      COADAPT_CHECK(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]), path,
                    ": node ", tags[i], " has a non-finite coordinate");
      COADAPT_CHECK(raw.nodes.emplace(tags[i], p).second, path, ": node tag ", tags[i],
                    " appears twice");
    }
    gmsh::vectorpair entities;
    gmsh::model::getEntities(entities);
    for (const auto& [dim, tag] : entities) {
      std::vector<int> types;
      std::vector<std::vector<std::size_t>> element_tags, node_tags;
      gmsh::model::mesh::getElements(types, element_tags, node_tags, dim, tag);
      std::vector<int> physical;
      gmsh::model::getPhysicalGroupsForEntity(dim, tag, physical);
      for (std::size_t k = 0; k < types.size(); ++k) {
        Block b;
        b.type = types[k];
        b.dim = dim;
        b.entity = tag;
        b.has_physical = !physical.empty();
        b.reference = physical.empty() ? tag : physical.front();
        b.name = element_name(b.type);
        b.elements = std::move(element_tags[k]);
        b.nodes = std::move(node_tags[k]);
        raw.blocks.push_back(std::move(b));
      }
    }
  });
  return raw;
}

// The pipe format between the reading child and the parent: a tag byte
// ('E' error message, 'R' result), then raw little-endian fields.
class Writer {
 public:
  void bytes(const void* p, std::size_t n) { out_.append(static_cast<const char*>(p), n); }
  template <typename T>
  void pod(const T& v) {
    bytes(&v, sizeof v);
  }
  template <typename T>
  void vec(const std::vector<T>& v) {
    pod<std::uint64_t>(v.size());
    bytes(v.data(), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    bytes(s.data(), s.size());
  }
  const std::string& data() const { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(const std::string& in) : in_(in) {}
  void bytes(void* p, std::size_t n) {
    COADAPT_VERIFY(pos_ + n <= in_.size(), "truncated gmsh reader message");
    std::memcpy(p, in_.data() + pos_, n);
    pos_ += n;
  }
  template <typename T>
  T pod() {
    T v;
    bytes(&v, sizeof v);
    return v;
  }
  template <typename T>
  std::vector<T> vec() {
    const auto n = pod<std::uint64_t>();
    COADAPT_VERIFY(n <= (in_.size() - pos_) / sizeof(T), "truncated gmsh reader message");
    std::vector<T> v(n);
    bytes(v.data(), n * sizeof(T));
    return v;
  }
  std::string str() {
    const auto v = vec<char>();
    return std::string(v.begin(), v.end());
  }

 private:
  const std::string& in_;
  std::size_t pos_ = 0;
};

std::string serialise(const RawGmsh& raw) {
  Writer w;
  w.pod<char>('R');
  w.pod<std::uint64_t>(raw.nodes.size());
  for (const auto& [tag, p] : raw.nodes) w.pod(tag), w.pod(p);
  w.pod<std::uint64_t>(raw.blocks.size());
  for (const Block& b : raw.blocks) {
    w.pod(b.type), w.pod(b.dim), w.pod(b.entity), w.pod(b.reference), w.pod(b.has_physical);
    w.str(b.name);
    w.vec(b.elements);
    w.vec(b.nodes);
  }
  return w.data();
}

RawGmsh deserialise(const std::string& data) {
  Reader r(data);
  COADAPT_VERIFY(r.pod<char>() == 'R', "bad gmsh reader message");
  RawGmsh raw;
  const auto n = r.pod<std::uint64_t>();
  for (std::uint64_t i = 0; i < n; ++i) {
    const auto tag = r.pod<std::size_t>();
    raw.nodes.emplace_hint(raw.nodes.end(), tag, r.pod<Point3>());
  }
  const auto nb = r.pod<std::uint64_t>();
  for (std::uint64_t i = 0; i < nb; ++i) {
    Block b;
    b.type = r.pod<int>(), b.dim = r.pod<int>(), b.entity = r.pod<int>(),
    b.reference = r.pod<int>();
    b.has_physical = r.pod<bool>();
    b.name = r.str();
    b.elements = r.vec<std::size_t>();
    b.nodes = r.vec<std::size_t>();
    raw.blocks.push_back(std::move(b));
  }
  return raw;
}

void write_all(int fd, const std::string& data) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

/// Reads the file with gmsh in a child process. gmsh 4.8's readers are not
/// hardened: fuzzing found malformed `$Entities` sections that corrupt the
/// heap. The child sends the parsed data (or gmsh's error) through a pipe;
/// a child that crashes, is killed, or runs past `kReadTimeout` seconds
/// leaves the caller with an `InputError`, never with a corrupted process.
RawGmsh read_raw(const std::string& path) {
  {
    std::ifstream probe(path);
    COADAPT_CHECK(probe.good(), path, ": cannot open file for reading");
  }
  std::error_code ec;
  const double mb = static_cast<double>(std::filesystem::file_size(path, ec)) / 1e6;
  const int timeout_s = static_cast<int>(60 + 2 * (ec ? 0 : mb));
  {
    Session warm_up;
  }  // initialise gmsh here once: every child inherits it (≈ 0.1 s each otherwise)
  int fds[2];
  COADAPT_VERIFY(::pipe(fds) == 0, "pipe() failed: ", std::strerror(errno));
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  COADAPT_VERIFY(pid >= 0, "fork() failed: ", std::strerror(errno));
  if (pid == 0) {
    ::close(fds[0]);
    // The child only reports through the pipe: its own output (gmsh's, or a
    // sanitizer's report when gmsh corrupts memory) goes nowhere, and a
    // crash is just a crash (no inherited libFuzzer/sanitizer crash handler
    // writing artifacts on the parent's behalf).
    const int null_fd = ::open("/dev/null", O_WRONLY);
    if (null_fd >= 0) ::dup2(null_fd, 1), ::dup2(null_fd, 2);
    if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(nullptr);
    for (const int sig : {SIGSEGV, SIGBUS, SIGABRT, SIGILL, SIGFPE}) ::signal(sig, SIG_DFL);
    int code = 0;
    std::string message;
    try {
      message = serialise(read_raw_here(path));
    } catch (const std::exception& e) {
      message = std::string("E") + e.what();
      code = 1;
    } catch (...) {
      message = "Eunknown exception";
      code = 1;
    }
    write_all(fds[1], message);
    ::close(fds[1]);
    ::_exit(code);
  }
  ::close(fds[1]);
  std::string data;
  char buffer[1 << 16];
  bool timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    data.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  COADAPT_CHECK(!timed_out, path, ": gmsh did not finish reading the file within ", timeout_s,
                " s");
  COADAPT_CHECK(!WIFSIGNALED(status), path, ": gmsh crashed reading the file (signal ",
                WTERMSIG(status), "): the file is malformed");
  if (!data.empty() && data[0] == 'E') throw InputError(data.substr(1));
  COADAPT_CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0 && !data.empty() && data[0] == 'R',
                path, ": gmsh stopped reading the file (exit status ",
                WIFEXITED(status) ? WEXITSTATUS(status) : -1, "): the file is malformed");
  return deserialise(data);
}

int nodes_per_element(int type) {
  switch (type) {
    case 15:
      return 1;  // point
    case 1:
      return 2;  // 2-node line
    case 2:
      return 3;  // 3-node triangle
    case 4:
      return 4;  // 4-node tetrahedron
    default:
      return 0;
  }
}

std::string element_name(int type) {
  std::string name;
  try {
    int dim = 0, order = 0, n = 0, primary = 0;
    std::vector<double> local;
    gmsh::model::mesh::getElementProperties(type, name, dim, order, n, local, primary);
  } catch (...) {
    name = "unknown";
  }
  return name;
}

/// Checks every block's element type and node references.
void check_blocks(const std::string& path, const RawGmsh& raw) {
  for (const Block& b : raw.blocks) {
    const int n = nodes_per_element(b.type);
    if (n == 0) {
      throw InputError(detail::concat(path, ": element type '", b.name, "' (gmsh type ", b.type,
                                      ") is not supported (points, 2-node lines, 3-node "
                                      "triangles and 4-node tetrahedra only)"));
    }
    COADAPT_CHECK(b.nodes.size() == n * b.elements.size(), path, ": element block of entity (",
                  b.dim, ", ", b.entity, ") has ", b.nodes.size(), " node tags for ",
                  b.elements.size(), " elements of ", n, " nodes");
    for (const std::size_t t : b.nodes)
      COADAPT_CHECK(raw.nodes.count(t), path, ": an element of entity (", b.dim, ", ", b.entity,
                    ") references node ", t, ", which the file does not define");
  }
}

/// Calls `f(block, k)` for every element of gmsh type `type`, in the order
/// of the element tags (so that a written and read mesh keeps its order).
template <typename F>
void for_each_element(const RawGmsh& raw, int type, F&& f) {
  std::vector<std::pair<std::size_t, std::pair<const Block*, std::size_t>>> order;
  for (const Block& b : raw.blocks)
    if (b.type == type)
      for (std::size_t k = 0; k < b.elements.size(); ++k) order.push_back({b.elements[k], {&b, k}});
  std::sort(order.begin(), order.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  for (const auto& [tag, where] : order) f(*where.first, where.second);
}

bool has_type(const RawGmsh& raw, int type) {
  return std::any_of(raw.blocks.begin(), raw.blocks.end(),
                     [&](const Block& b) { return b.type == type && !b.nodes.empty(); });
}

/// Node tags used by blocks of the given types, sorted; and tag -> index.
std::map<std::size_t, int> used_nodes(const RawGmsh& raw, const std::set<int>& types) {
  std::map<std::size_t, int> index;
  for (const Block& b : raw.blocks)
    if (types.count(b.type))
      for (const std::size_t t : b.nodes) index.emplace(t, 0);
  int i = 0;
  for (auto& [tag, k] : index) k = i++;
  return index;
}

}  // namespace

int gmsh_dimension(const std::string& path) {
  const RawGmsh raw = read_raw(path);
  if (has_type(raw, 4)) return 3;
  for (const auto& [tag, p] : raw.nodes)
    if (p[2] != 0) return 3;
  return 2;
}

Mesh read_gmsh(const std::string& path, double ridge_angle) {
  const RawGmsh raw = read_raw(path);
  check_blocks(path, raw);
  COADAPT_CHECK(!has_type(raw, 4), path,
                ": a 3D mesh with tetrahedra; this command needs a 2D triangle mesh");
  COADAPT_CHECK(has_type(raw, 2), path, ": no triangles in the file");
  const auto index = used_nodes(raw, {2});
  Mesh mesh;
  mesh.points.resize(index.size());
  for (const auto& [tag, i] : index) {
    const Point3& p = raw.nodes.at(tag);
    COADAPT_CHECK(p[2] == 0, path, ": node ", tag, " has z = ", p[2],
                  "; a 2D mesh must lie in the plane z = 0");
    mesh.points[i] = {p[0], p[1]};
  }
  const auto at = [&](std::size_t tag, const Block& b) {
    const auto it = index.find(tag);
    COADAPT_CHECK(it != index.end(), path, ": node ", tag, " of a ", b.type == 1 ? "line" : "point",
                  " of entity (", b.dim, ", ", b.entity, ") is not a vertex of any triangle");
    return it->second;
  };
  std::vector<int> required;
  for_each_element(raw, 2, [&](const Block& b, std::size_t k) {
    const std::size_t* n = &b.nodes[3 * k];
    mesh.triangles.push_back({index.at(n[0]), index.at(n[1]), index.at(n[2])});
    mesh.triangle_regions.push_back(b.has_physical ? b.reference : 0);
  });
  const bool has_edges = has_type(raw, 1);
  for_each_element(raw, 1, [&](const Block& b, std::size_t k) {
    mesh.edges.push_back({at(b.nodes[2 * k], b), at(b.nodes[2 * k + 1], b)});
    mesh.edge_markers.push_back(b.reference);
  });
  for_each_element(raw, 15,
                   [&](const Block& b, std::size_t k) { required.push_back(at(b.nodes[k], b)); });
  // Point elements declare the corners (as medit's Corners).
  detail::finish_planar_mesh(mesh, required, has_edges, has_type(raw, 15) ? 180 : ridge_angle,
                             path);
  mesh.validate(path);
  return mesh;
}

VolumeMesh read_gmsh_volume(const std::string& path) {
  const RawGmsh raw = read_raw(path);
  check_blocks(path, raw);
  COADAPT_CHECK(has_type(raw, 4) || has_type(raw, 2), path,
                ": no tetrahedra or triangles in the file");
  const auto index = used_nodes(raw, {4, 2, 1, 15});
  const bool volume = has_type(raw, 4);
  VolumeMesh mesh;
  mesh.points.resize(index.size());
  mesh.vertex_refs.assign(index.size(), 0);
  for (const auto& [tag, i] : index) mesh.points[i] = raw.nodes.at(tag);
  for_each_element(raw, 4, [&](const Block& b, std::size_t k) {
    const std::size_t* n = &b.nodes[4 * k];
    mesh.tetrahedra.push_back({index.at(n[0]), index.at(n[1]), index.at(n[2]), index.at(n[3])});
    mesh.tetrahedron_regions.push_back(b.has_physical ? b.reference : 0);
  });
  for_each_element(raw, 2, [&](const Block& b, std::size_t k) {
    const std::size_t* n = &b.nodes[3 * k];
    mesh.triangles.push_back({index.at(n[0]), index.at(n[1]), index.at(n[2])});
    // A surface mesh's triangles carry regions (0 without a physical group).
    mesh.triangle_markers.push_back(volume || b.has_physical ? b.reference : 0);
  });
  for_each_element(raw, 1, [&](const Block& b, std::size_t k) {
    mesh.edges.push_back({index.at(b.nodes[2 * k]), index.at(b.nodes[2 * k + 1])});
    mesh.edge_markers.push_back(b.reference);
  });
  for_each_element(raw, 15, [&](const Block& b, std::size_t k) {
    mesh.corners.push_back(index.at(b.nodes[k]));
  });
  std::sort(mesh.corners.begin(), mesh.corners.end());
  mesh.corners.erase(std::unique(mesh.corners.begin(), mesh.corners.end()), mesh.corners.end());
  detail::reorient_if_all_negative(mesh);
  mesh.validate(path);
  return mesh;
}

namespace {

/// Elements of one gmsh type grouped by reference, for the writer: element
/// tags (`first_tag` + index, keeping the mesh's order) and node tags (1-based).
struct Group {
  std::vector<std::size_t> elements, nodes;
};
using Groups = std::map<int, Group>;

template <std::size_t N>
Groups group(const std::vector<std::array<int, N>>& elements, const std::vector<int>& refs,
             std::size_t& first_tag) {
  Groups g;
  for (std::size_t e = 0; e < elements.size(); ++e) {
    Group& grp = g[refs.empty() ? 0 : refs[e]];
    grp.elements.push_back(first_tag + e);
    for (const int v : elements[e]) grp.nodes.push_back(static_cast<std::size_t>(v) + 1);
  }
  first_tag += elements.size();
  return g;
}

/// Writes the current model to `path` atomically: gmsh writes a temporary
/// `.msh` beside it, which is renamed onto `path`.
void write_model(const std::string& path) {
  write_path_atomically(
      path,
      [&](const std::string& tmp) {
        guarded(path, "write", [&] {
          gmsh::option::setNumber("Mesh.MshFileVersion", 4.1);
          gmsh::option::setNumber("Mesh.Binary", 0);
          gmsh::option::setNumber("Mesh.SaveAll", 1);
          gmsh::write(tmp);
        });
        std::error_code ec;
        COADAPT_CHECK(std::filesystem::file_size(tmp, ec) > 0 && !ec, path, ": gmsh wrote nothing");
      },
      ".msh");
}

/// Discrete entities 1, 2, … of dimension `dim`, one per reference of
/// `groups` (in reference order). Nodes need an entity before elements can
/// reference them, so entities come first.
void add_entities(int dim, const Groups& groups) {
  for (std::size_t e = 1; e <= groups.size(); ++e)
    gmsh::model::addDiscreteEntity(dim, static_cast<int>(e));
}

/// The elements of `groups` on the entities `add_entities` made, with a
/// physical group per reference when it is > 0.
void add_elements(int dim, int type, const Groups& groups) {
  int entity = 0;
  for (const auto& [ref, grp] : groups) {
    gmsh::model::mesh::addElementsByType(++entity, type, grp.elements, grp.nodes);
    if (ref > 0) gmsh::model::addPhysicalGroup(dim, {entity}, ref);
  }
}

/// All nodes (tags 1..#V) on entity 1 of dimension `dim`.
void add_nodes(int dim, const std::vector<Point3>& points) {
  std::vector<std::size_t> tags(points.size());
  std::vector<double> coords;
  coords.reserve(3 * points.size());
  for (std::size_t v = 0; v < points.size(); ++v) {
    tags[v] = v + 1;
    coords.insert(coords.end(), points[v].begin(), points[v].end());
  }
  gmsh::model::mesh::addNodes(dim, 1, tags, coords);
}

void check_positive(const std::vector<int>& markers, const std::string& path, const char* what) {
  for (const int m : markers)
    COADAPT_CHECK(m > 0, path, ": ", what, " ", m,
                  " cannot be written to Gmsh (physical tags must be > 0)");
}

void add_corners(const std::vector<int>& corners, std::size_t& next_element) {
  if (corners.empty()) return;
  gmsh::model::addDiscreteEntity(0, 1);
  std::vector<std::size_t> tags(corners.size()), nodes(corners.size());
  for (std::size_t i = 0; i < corners.size(); ++i) {
    tags[i] = next_element++;
    nodes[i] = static_cast<std::size_t>(corners[i]) + 1;
  }
  gmsh::model::mesh::addElementsByType(1, 15, tags, nodes);
  const int group = gmsh::model::addPhysicalGroup(0, {1}, 1);
  gmsh::model::setPhysicalName(0, group, "corners");
}

}  // namespace

void write_gmsh(const Mesh& mesh, const std::string& path) {
  mesh.validate(path);
  check_positive(mesh.edge_markers, path, "edge marker");
  Session session;
  guarded(path, "build the model for", [&] {
    gmsh::model::add("coadapt");
    std::size_t next = 1;
    const Groups surfaces = group(mesh.triangles, mesh.triangle_regions, next);
    add_entities(2, surfaces);
    std::vector<Point3> points(mesh.points.size());
    for (std::size_t v = 0; v < points.size(); ++v)
      points[v] = {mesh.points[v][0], mesh.points[v][1], 0};
    add_nodes(2, points);
    add_elements(2, 2, surfaces);
    const Groups curves = group(mesh.edges, mesh.edge_markers, next);
    add_entities(1, curves);
    add_elements(1, 1, curves);
    std::vector<int> corners;
    for (int v = 0; v < mesh.n_vertices(); ++v)
      if (mesh.vertex_kinds[v] == VertexKind::Corner) corners.push_back(v);
    add_corners(corners, next);
  });
  write_model(path);
}

void write_gmsh_volume(const VolumeMesh& mesh, const std::string& path) {
  mesh.validate(path);
  check_positive(mesh.edge_markers, path, "edge marker");
  const bool volume = !mesh.tetrahedra.empty();
  if (volume) check_positive(mesh.triangle_markers, path, "triangle marker");
  Session session;
  guarded(path, "build the model for", [&] {
    gmsh::model::add("coadapt");
    std::size_t next = 1;
    const Groups volumes = group(mesh.tetrahedra, mesh.tetrahedron_regions, next);
    const Groups faces = group(mesh.triangles, mesh.triangle_markers, next);
    add_entities(3, volumes);
    add_entities(2, faces);
    add_nodes(volume ? 3 : 2, mesh.points);
    add_elements(3, 4, volumes);
    add_elements(2, 2, faces);
    const Groups curves = group(mesh.edges, mesh.edge_markers, next);
    add_entities(1, curves);
    add_elements(1, 1, curves);
    add_corners(mesh.corners, next);
  });
  write_model(path);
}

}  // namespace coadapt

extern "C" COADAPT_GMSH_EXPORT const coadapt::detail::GmshIo* coadapt_gmsh_io() {
  static const coadapt::detail::GmshIo io{coadapt::gmsh_dimension, coadapt::read_gmsh,
                                          coadapt::read_gmsh_volume, coadapt::write_gmsh,
                                          coadapt::write_gmsh_volume};
  return &io;
}
