#include "simready/tet/tetgen_check.hpp"
#include "simready/tet/tetrahedralize.hpp"

#include <fmt/format.h>

// Debian's libtet was built with TETLIBRARY: terminatetetgen() throws the error code, and the
// inline functions of the header must agree with the library.
#define TETLIBRARY
#include <tetgen.h>

#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <cstring>
#include <mutex>
#include <numeric>
#include <vector>

namespace simready::tet {
namespace {

std::string tetgen_error_text(int code) {
  switch (code) {
    case 1: return "out of memory";
    case 2: return "internal error in TetGen";
    case 3: return "a self-intersection was detected";
    case 4: return "a very small input feature size was detected";
    case 5: return "two very close input facets were detected";
    case 10: return "an input error was detected";
    default: return "TetGen failed with code " + std::to_string(code);
  }
}

}  // namespace

namespace {

/// What the child process reports back through its pipe.
struct ChildReport {
  int accepted = 0;
  int error_code = 0;
  std::uint64_t tetrahedra = 0;
  std::uint64_t points = 0;
  std::uint64_t faces = 0;
  int first_number = 0;
  std::uint64_t points_moved = 0;  ///< input points TetGen did not keep in place (merged as duplicates)
  int with_mesh = 0;  ///< the arrays follow: points (3 doubles), tets (4 int32)
};

/// Runs TetGen in this (child) process and writes what it found to \p fd: the report, then the
/// mesh arrays when \p with_mesh.
void run_tetgen(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, const std::string& switches,
                bool with_mesh, int fd);

bool write_all(int fd, const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

void run_tetgen(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, const std::string& switches,
                bool with_mesh, int fd) {
  ChildReport report;
  tetgenio in, out;
  in.firstnumber = 0;
  in.numberofpoints = static_cast<int>(points.size());
  in.pointlist = new REAL[3 * points.size()];
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 3; ++k) in.pointlist[3 * i + k] = points[i][k];
  in.numberoffacets = static_cast<int>(triangles.size());
  in.facetlist = new tetgenio::facet[triangles.size()];
  in.facetmarkerlist = new int[triangles.size()];
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    tetgenio::facet& facet = in.facetlist[f];
    tetgenio::init(&facet);
    facet.numberofpolygons = 1;
    facet.polygonlist = new tetgenio::polygon[1];
    tetgenio::init(&facet.polygonlist[0]);
    facet.polygonlist[0].numberofvertices = 3;
    facet.polygonlist[0].vertexlist = new int[3];
    for (int k = 0; k < 3; ++k) facet.polygonlist[0].vertexlist[k] = static_cast<int>(triangles[f][k]);
    in.facetmarkerlist[f] = 1;
  }
  std::vector<char> buffer(switches.begin(), switches.end());
  buffer.push_back('\0');
  try {
    tetrahedralize(buffer.data(), &in, &out);
    report.accepted = out.numberoftetrahedra > 0 && out.numberofcorners == 4;
    report.tetrahedra = static_cast<std::uint64_t>(out.numberoftetrahedra);
    report.points = static_cast<std::uint64_t>(out.numberofpoints);
    report.faces = static_cast<std::uint64_t>(out.numberoftrifaces);
    report.first_number = out.firstnumber;
    // -Y keeps the surface: its points come first, in order. One that moved was merged into a
    // (near-)coincident one: the surface is not what TetGen meshed.
    for (std::size_t i = 0; i < points.size(); ++i)
      if (i >= static_cast<std::size_t>(out.numberofpoints) || out.pointlist[3 * i] != points[i].x() ||
          out.pointlist[3 * i + 1] != points[i].y() || out.pointlist[3 * i + 2] != points[i].z())
        ++report.points_moved;
    if (report.points_moved) report.accepted = 0;
  } catch (int code) {
    report.error_code = code;
  }
  report.with_mesh = with_mesh && report.accepted;
  std::fflush(nullptr);
  write_all(fd, &report, sizeof report);
  if (report.with_mesh) {
    write_all(fd, out.pointlist, sizeof(REAL) * 3 * report.points);
    // The boundary faces stay behind: -Y keeps the input's, which the parent has.
    const std::vector<std::int32_t> ints(out.tetrahedronlist, out.tetrahedronlist + 4 * report.tetrahedra);
    write_all(fd, ints.data(), sizeof(std::int32_t) * ints.size());
  }
}

/// What came back from the child.
struct ChildOutcome {
  ChildReport report;
  bool answered = false;
  std::vector<char> mesh_bytes;
  std::string message;  ///< set when TetGen refused or crashed
};

ChildOutcome run_in_child(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                          const std::string& switches, bool with_mesh);

}  // namespace

TetgenCheck tetgen_accepts(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                           const std::string& extra_switches) {
  TetgenCheck result;
  const auto t0 = std::chrono::steady_clock::now();
  const ChildOutcome outcome = run_in_child(points, triangles, "pY" + extra_switches, false);
  result.accepted = outcome.answered && outcome.report.accepted != 0;
  result.error_code = outcome.report.error_code;
  result.tetrahedra = outcome.report.tetrahedra;
  result.points = outcome.report.points;
  result.message = outcome.message;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

namespace {

ChildOutcome run_in_child(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                          const std::string& switches, bool with_mesh) {
  // TetGen 1.5 (Debian's libtet) frees its memory twice when it rejects a surface in library
  // mode and crashes the process. So it runs in a child process: a refusal or a crash of TetGen
  // is a verdict on the surface, never the end of simready. TetGen's own words come back through
  // its standard output.
  ChildOutcome outcome;
  // One child at a time: a child forked while another's pipes are open would inherit their write
  // ends and hold them open, so parts checked side by side would wait on each other's TetGen.
  static std::mutex one_child;
  const std::lock_guard<std::mutex> lock(one_child);
  int report_pipe[2], text_pipe[2];
  if (::pipe(report_pipe) != 0 || ::pipe(text_pipe) != 0) throw std::runtime_error("tetgen: cannot create a pipe");
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("tetgen: cannot fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::close(report_pipe[0]);
    ::close(text_pipe[0]);
    ::dup2(text_pipe[1], STDOUT_FILENO);
    ::dup2(text_pipe[1], STDERR_FILENO);
    std::setvbuf(stdout, nullptr, _IONBF, 0);  // TetGen's words must survive its crash
    run_tetgen(points, triangles, switches, with_mesh, report_pipe[1]);
    ::_exit(0);
  }
  ::close(report_pipe[1]);
  ::close(text_pipe[1]);
  std::string text;
  std::vector<char> bytes;
  // Read both pipes until the child closes them.
  pollfd fds[2] = {{report_pipe[0], POLLIN, 0}, {text_pipe[0], POLLIN, 0}};
  int open_fds = 2;
  while (open_fds > 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (pollfd& p : fds) {
      if (p.fd < 0 || !(p.revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char chunk[4096];
      const ssize_t n = ::read(p.fd, chunk, sizeof chunk);
      if (n <= 0) {
        ::close(p.fd);
        p.fd = -1;
        --open_fds;
      } else if (p.fd == report_pipe[0]) {
        bytes.insert(bytes.end(), chunk, chunk + n);
      } else if (text.size() < 65536) {
        text.append(chunk, static_cast<std::size_t>(n));
      }
    }
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  // The last lines TetGen printed say why, better than its code.
  std::string said;
  {
    std::size_t end = text.find_last_not_of(" \n\r\t");
    if (end != std::string::npos) {
      std::size_t begin = end;
      for (int lines = 0; begin > 0 && lines < 3; --begin)
        if (text[begin - 1] == '\n' && ++lines == 3) break;
      said = text.substr(begin, end + 1 - begin);
      for (char& c : said)
        if (c == '\n') c = ' ';
    }
  }
  ChildReport& report = outcome.report;
  if (bytes.size() >= sizeof report) {
    std::memcpy(&report, bytes.data(), sizeof report);
    outcome.answered = true;
    if (report.with_mesh) {
      const std::size_t need = sizeof(double) * 3 * report.points + sizeof(std::int32_t) * 4 * report.tetrahedra;
      if (bytes.size() - sizeof report != need) {
        outcome.answered = false;
        outcome.message = "TetGen's mesh came back incomplete";
      } else {
        outcome.mesh_bytes.assign(bytes.begin() + sizeof report, bytes.end());
      }
    }
    if (outcome.answered && !report.accepted)
      outcome.message = report.error_code    ? tetgen_error_text(report.error_code)
                        : report.points_moved ? fmt::format("TetGen merged {} surface points into coincident ones "
                                                            "(points closer than its tolerance)", report.points_moved)
                                              : "TetGen produced no tetrahedra";
  } else {
    outcome.message = WIFSIGNALED(status) ? "TetGen rejected the surface and crashed (signal " + std::to_string(WTERMSIG(status)) + ")"
                                          : "TetGen ended without an answer";
  }
  if ((!outcome.answered || !report.accepted) && !report.points_moved && !said.empty()) outcome.message += ": " + said;
  return outcome;
}

}  // namespace

namespace {

/// TetGen fills every closed region of the facets, inner cavities too (a shell oriented inward:
/// the hollow of a bone). Regions of tets connected through non-surface faces are kept when they
/// touch the surface from its inner side (the tet's outward face has the surface's orientation),
/// dropped when from its outer side. Returns how many tets were dropped.
std::size_t remove_cavity_tets(TetMesh& m) {
  struct Face {
    std::array<Index, 3> key;  ///< sorted
    std::uint32_t owner;       ///< tet index, or kSurface + triangle index
    bool even;                 ///< the corner order is an even permutation of key
  };
  constexpr std::uint32_t kSurface = 0x80000000u;
  auto make = [](Index a, Index b, Index c, std::uint32_t owner) {
    Face f{{a, b, c}, owner, true};
    // Sort with a parity count: each swap flips the parity.
    if (f.key[0] > f.key[1]) std::swap(f.key[0], f.key[1]), f.even = !f.even;
    if (f.key[1] > f.key[2]) std::swap(f.key[1], f.key[2]), f.even = !f.even;
    if (f.key[0] > f.key[1]) std::swap(f.key[0], f.key[1]), f.even = !f.even;
    return f;
  };
  std::vector<Face> faces;
  faces.reserve(4 * m.tets.size() + m.boundary.size());
  for (std::uint32_t t = 0; t < m.tets.size(); ++t) {
    const Tet& v = m.tets[t];  // positively oriented: these faces point out of the tet
    faces.push_back(make(v[1], v[2], v[3], t));
    faces.push_back(make(v[0], v[3], v[2], t));
    faces.push_back(make(v[0], v[1], v[3], t));
    faces.push_back(make(v[0], v[2], v[1], t));
  }
  for (std::uint32_t f = 0; f < m.boundary.size(); ++f)
    faces.push_back(make(m.boundary[f][0], m.boundary[f][1], m.boundary[f][2], kSurface | f));
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) { return a.key != b.key ? a.key < b.key : a.owner < b.owner; });
  // Union-find over tets through shared non-surface faces; votes per tet from surface faces.
  std::vector<std::uint32_t> parent(m.tets.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<int> vote(m.tets.size(), 0);  // +1: inside the surface, -1: outside
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i;
    while (j < faces.size() && faces[j].key == faces[i].key) ++j;
    const Face* surface = nullptr;
    for (std::size_t k = i; k < j; ++k)
      if (faces[k].owner & kSurface) surface = &faces[k];
    if (surface) {
      for (std::size_t k = i; k < j; ++k)
        if (!(faces[k].owner & kSurface)) vote[faces[k].owner] += faces[k].even == surface->even ? 1 : -1;
    } else if (j - i == 2) {
      parent[find(faces[i].owner)] = find(faces[i + 1].owner);
    }
    i = j;
  }
  std::vector<int> region_vote(m.tets.size(), 0);
  for (std::uint32_t t = 0; t < m.tets.size(); ++t) region_vote[find(t)] += vote[t];
  std::vector<Tet> kept;
  kept.reserve(m.tets.size());
  for (std::uint32_t t = 0; t < m.tets.size(); ++t)
    if (region_vote[find(t)] >= 0) kept.push_back(m.tets[t]);
  const std::size_t dropped = m.tets.size() - kept.size();
  m.tets = std::move(kept);
  if (dropped) {
    // Steiner points inside the cavities are left without a tet: drop them, keeping the order
    // (the surface's points stay first).
    std::vector<Index> map(m.points.size(), kNone);
    for (const Tet& t : m.tets)
      for (Index p : t) map[p] = 0;
    for (const Triangle& t : m.boundary)
      for (Index p : t) map[p] = 0;
    std::vector<Vec3> points;
    for (std::size_t p = 0; p < m.points.size(); ++p)
      if (map[p] == 0) {
        map[p] = static_cast<Index>(points.size());
        points.push_back(m.points[p]);
      }
    for (Tet& t : m.tets)
      for (Index& p : t) p = map[p];
    for (Triangle& t : m.boundary)
      for (Index& p : t) p = map[p];
    m.points = std::move(points);
  }
  return dropped;
}

}  // namespace

std::string tetgen_switches(const TetOptions& options) {
  // z: zero-based indices. Not Q: TetGen's last words say why it refused.
  std::string s = "pYz";
  if (options.radius_edge_ratio > 0) s += fmt::format("q{:g}", options.radius_edge_ratio);
  if (options.max_volume > 0) s += fmt::format("a{:.17g}", options.max_volume);
  return s;
}

TetResult tetrahedralize_surface(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                                 const TetOptions& options) {
  TetResult result;
  const auto t0 = std::chrono::steady_clock::now();
  const ChildOutcome outcome = run_in_child(points, triangles, tetgen_switches(options), true);
  result.ok = outcome.answered && outcome.report.accepted;
  result.message = outcome.message;
  if (result.ok) {
    const ChildReport& r = outcome.report;
    const char* p = outcome.mesh_bytes.data();
    TetMesh& m = result.mesh;
    m.points.resize(r.points);
    for (std::size_t i = 0; i < r.points; ++i, p += 3 * sizeof(double)) std::memcpy(m.points[i].data(), p, 3 * sizeof(double));
    const std::int64_t shift = r.first_number;
    auto index = [&](const char* at) {
      std::int32_t v;
      std::memcpy(&v, at, sizeof v);
      const std::int64_t i = std::int64_t(v) - shift;
      if (i < 0 || i >= static_cast<std::int64_t>(r.points)) throw std::runtime_error("tetgen: index out of range in its output");
      return static_cast<Index>(i);
    };
    m.tets.resize(r.tetrahedra);
    for (std::size_t t = 0; t < r.tetrahedra; ++t, p += 4 * sizeof(std::int32_t)) {
      Tet tet;
      for (int k = 0; k < 4; ++k) tet[k] = index(p + k * sizeof(std::int32_t));
      if (signed_volume6(m.points[tet[0]], m.points[tet[1]], m.points[tet[2]], m.points[tet[3]]) < 0) std::swap(tet[2], tet[3]);
      m.tets[t] = tet;
    }
    // The boundary is the input surface: -Y keeps it, and its points come first and in order.
    m.boundary = triangles;
    const std::size_t cavity_tets = remove_cavity_tets(m);
    if (cavity_tets && m.tets.empty()) {
      result.ok = false;
      result.message = "the surface encloses only cavities";
    }
    m.tet_region.assign(m.tets.size(), 0);
    m.boundary_region.assign(m.boundary.size(), 0);
    m.region_names = {""};
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace simready::tet
