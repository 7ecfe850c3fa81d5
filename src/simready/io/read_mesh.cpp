#include "simready/io/read_mesh.hpp"

#include "simready/error.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace simready::io {

std::string lowercase_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

std::string read_file_bytes(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, "is a directory, not a mesh file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open file: ") + std::strerror(errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(path, "read error");
  return std::move(buffer).str();
}

Mesh read_mesh(const std::string& path, Warnings* warnings) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, "is a directory, not a mesh file");
  const std::string ext = lowercase_extension(path);
  if (ext == "obj") return read_obj(path, warnings);
  if (ext == "gltf" || ext == "glb") return read_gltf(path, warnings);
  if (ext == "ply") return read_ply(path, warnings);
  if (ext == "stl") return read_stl(path, warnings);
  if (ext == "off") return read_off(path, warnings);
  throw InputError(path, "unknown file type '" + (ext.empty() ? std::string("(no extension)") : "." + ext) +
                             "' (supported: .obj .gltf .glb .ply .stl .off)");
}

}  // namespace simready::io
