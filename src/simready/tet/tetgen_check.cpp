#include "simready/tet/tetgen_check.hpp"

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
};

/// Runs TetGen in this (child) process; returns what it found.
ChildReport run_tetgen(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, const std::string& switches) {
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
    report.accepted = out.numberoftetrahedra > 0;
    report.tetrahedra = static_cast<std::uint64_t>(out.numberoftetrahedra);
    report.points = static_cast<std::uint64_t>(out.numberofpoints);
  } catch (int code) {
    report.error_code = code;
  }
  return report;
}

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

}  // namespace

TetgenCheck tetgen_accepts(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                           const std::string& extra_switches) {
  // TetGen 1.5 (Debian's libtet) frees its memory twice when it rejects a surface in library
  // mode and crashes the process. So it runs in a child process: a refusal or a crash of TetGen
  // is a verdict on the surface, never the end of simready. TetGen's own words come back through
  // its standard output.
  TetgenCheck result;
  const auto t0 = std::chrono::steady_clock::now();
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
    const ChildReport report = run_tetgen(points, triangles, "pY" + extra_switches);
    std::fflush(nullptr);
    write_all(report_pipe[1], &report, sizeof report);
    ::_exit(0);
  }
  ::close(report_pipe[1]);
  ::close(text_pipe[1]);
  std::string text;
  ChildReport report;
  std::size_t report_bytes = 0;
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
        const std::size_t take = std::min(sizeof report - report_bytes, static_cast<std::size_t>(n));
        std::memcpy(reinterpret_cast<char*>(&report) + report_bytes, chunk, take);
        report_bytes += take;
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
  if (report_bytes == sizeof report) {
    result.accepted = report.accepted != 0;
    result.error_code = report.error_code;
    result.tetrahedra = report.tetrahedra;
    result.points = report.points;
    if (!result.accepted)
      result.message = report.error_code ? tetgen_error_text(report.error_code) : "TetGen produced no tetrahedra";
  } else {
    result.message = WIFSIGNALED(status) ? "TetGen rejected the surface and crashed (signal " + std::to_string(WTERMSIG(status)) + ")"
                                         : "TetGen ended without an answer";
  }
  if (!result.accepted && !said.empty()) result.message += ": " + said;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace simready::tet
