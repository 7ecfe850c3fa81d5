#include "simready/error.hpp"
#include "simready/io/write_mesh.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace simready::io {
namespace {

/// Creates a fresh temporary file next to \p target (same folder, so rename is atomic).
/// Opened with mode 0666 so the user's umask applies, as for any file the tool writes.
std::string create_temporary_beside(const std::string& target) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(target);
  const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
  for (int attempt = 0; attempt < 100; ++attempt) {
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    const std::string name = "." + p.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                             std::to_string(counter++) + "-" + std::to_string(stamp % 1000000);
    const std::string candidate = (dir / name).string();
    const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      return candidate;
    }
    if (errno != EEXIST) throw InputError(target, std::string("cannot create output file: ") + std::strerror(errno));
  }
  throw InputError(target, "cannot create a temporary file beside the output");
}

}  // namespace

void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& fill) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, "output path is a directory");
  const std::string temporary = create_temporary_beside(path);
  try {
    {
      std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
      if (!out) throw InputError(path, std::string("cannot write output file: ") + std::strerror(errno));
      fill(out);
      out.flush();
      if (!out) throw InputError(path, "write failed (disk full?)");
    }
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
      throw InputError(path, std::string("cannot replace output file: ") + std::strerror(errno));
  } catch (...) {
    std::remove(temporary.c_str());
    throw;
  }
}

}  // namespace simready::io
