#include "simready/io/textures.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <vector>

namespace simready {
namespace {

std::string join(const std::string& dir, const std::string& file) {
  if (dir.empty() || (!file.empty() && file.front() == '/')) return file;
  return dir.back() == '/' ? dir + file : dir + "/" + file;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

/// The file name of a `map_Kd` statement: what follows the options (`-o u v w`, `-s ...`, ...).
std::string map_file(const std::string& rest) {
  std::istringstream in(rest);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  // Options take one to three numeric or on/off arguments; the file name is the last word(s).
  std::size_t i = 0;
  while (i < words.size() && words[i].size() > 1 && words[i][0] == '-') {
    ++i;
    while (i < words.size() && (words[i] == "on" || words[i] == "off" ||
                                words[i].find_first_not_of("0123456789.-+eE") == std::string::npos))
      ++i;
  }
  std::string file;
  for (; i < words.size(); ++i) file += (file.empty() ? "" : " ") + words[i];
  return file;
}

std::uint32_t be32(const unsigned char* p) { return (p[0] << 24) | (p[1] << 16) | (p[2] << 8) | p[3]; }

}  // namespace

std::map<std::string, std::string> diffuse_textures(const Mesh& mesh) {
  std::map<std::string, std::string> out;
  for (const std::string& lib : mesh.material_libraries) {
    std::ifstream in(join(mesh.source_dir, lib));
    if (!in) continue;
    std::string line, current;
    while (std::getline(in, line)) {
      line = trim(line);
      if (line.rfind("newmtl", 0) == 0) current = trim(line.substr(6));
      else if (line.rfind("map_Kd", 0) == 0 && !current.empty()) {
        std::string file = map_file(line.substr(6));
        // Files written on Windows name textures with backslashes (assimp's spider: `.\tex.jpg`).
        std::replace(file.begin(), file.end(), '\\', '/');
        if (file.rfind("./", 0) == 0) file.erase(0, 2);
        if (!file.empty()) out[current] = join(mesh.source_dir, file);
      }
    }
  }
  return out;
}

std::optional<std::array<int, 2>> image_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  unsigned char head[24] = {};
  in.read(reinterpret_cast<char*>(head), sizeof head);
  if (in.gcount() >= 24 && head[0] == 0x89 && head[1] == 'P' && head[2] == 'N' && head[3] == 'G')
    return std::array<int, 2>{static_cast<int>(be32(head + 16)), static_cast<int>(be32(head + 20))};
  if (in.gcount() >= 2 && head[0] == 0xFF && head[1] == 0xD8) {
    // Walk the JPEG markers to a start-of-frame (SOF0..SOF15 except DHT, JPG, DAC).
    in.clear();
    in.seekg(2);
    for (;;) {
      int c = in.get();
      while (c != EOF && c != 0xFF) c = in.get();
      while (c == 0xFF) c = in.get();
      if (c == EOF) return std::nullopt;
      unsigned char len[2];
      if (!in.read(reinterpret_cast<char*>(len), 2)) return std::nullopt;
      const int length = (len[0] << 8) | len[1];
      if (c >= 0xC0 && c <= 0xCF && c != 0xC4 && c != 0xC8 && c != 0xCC) {
        unsigned char sof[5];
        if (!in.read(reinterpret_cast<char*>(sof), 5)) return std::nullopt;
        return std::array<int, 2>{(sof[3] << 8) | sof[4], (sof[1] << 8) | sof[2]};
      }
      if (length < 2) return std::nullopt;
      in.seekg(length - 2, std::ios::cur);
    }
  }
  return std::nullopt;
}

}  // namespace simready
