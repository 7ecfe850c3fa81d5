// Our own OBJ parser rather than tinyobjloader (Debian's 2.0.0rc10): tinyobjloader does not join
// `\` continuation lines, turns malformed numbers silently into 0 and reports no line numbers, and
// users of a repair tool need to be told exactly which line of a broken file is wrong.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string_view>

namespace simready::io {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/// Splits a logical line into whitespace-separated tokens, stopping at a `#` comment.
void tokenize(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    if (i >= line.size() || line[i] == '#') break;
    std::size_t j = i;
    while (j < line.size() && !is_space(line[j])) ++j;
    tokens.push_back(line.substr(i, j - i));
    i = j;
  }
}

/// The text after the keyword, trimmed, comments kept out (names may contain spaces).
std::string rest_of_line(std::string_view line, std::string_view keyword) {
  std::size_t i = line.find(keyword) + keyword.size();
  std::size_t end = line.find('#', i);
  if (end == std::string_view::npos) end = line.size();
  while (i < end && is_space(line[i])) ++i;
  while (end > i && is_space(line[end - 1])) --end;
  return std::string(line.substr(i, end - i));
}

class ObjParser {
 public:
  ObjParser(const std::string& name, const std::string& source_dir, Warnings* warnings)
      : name_(name), source_dir_(source_dir), warnings_(warnings) {
    mesh_.source_dir = source_dir;
  }

  Mesh parse(const std::string& text) {
    // Some exporters (SOFA's among them) write the C string terminator: NUL bytes at the very end
    // are padding, not content. A NUL anywhere else means the file is not text.
    std::size_t size = text.size();
    while (size > 0 && text[size - 1] == '\0') --size;
    if (size < text.size() && warnings_)
      warnings_->push_back(name_ + ": ignored " + std::to_string(text.size() - size) + " NUL byte(s) at the end of the file");
    std::string logical;
    std::size_t pos = 0;
    long physical_line = 0;
    while (pos < size) {
      // Assemble one logical line: a trailing backslash continues it on the next physical line.
      logical.clear();
      const long first_line = physical_line + 1;
      while (pos < size) {
        std::size_t nl = text.find('\n', pos);
        if (nl == std::string::npos || nl > size) nl = size;
        ++physical_line;
        std::string_view piece(text.data() + pos, nl - pos);
        pos = nl + 1;
        while (!piece.empty() && (piece.back() == '\r' || piece.back() == ' ' || piece.back() == '\t'))
          piece.remove_suffix(1);
        if (!piece.empty() && piece.back() == '\\') {
          piece.remove_suffix(1);
          logical.append(piece);
          logical.push_back(' ');
          continue;
        }
        logical.append(piece);
        break;
      }
      line_ = first_line;
      if (logical.find('\0') != std::string::npos) fail("binary data (NUL byte) in a text OBJ file");
      parse_line(logical);
    }
    finish();
    return std::move(mesh_);
  }

 private:
  [[noreturn]] void fail(const std::string& problem) const { throw InputError(name_, line_, problem); }

  double parse_number(std::string_view token, const char* what) const {
    if (!token.empty() && token.front() == '+') token.remove_prefix(1);
    double value = 0.0;
    auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (ec == std::errc::result_out_of_range) fail(std::string(what) + " '" + std::string(token) + "' is out of range");
    if (ec != std::errc() || end != token.data() + token.size())
      fail(std::string("malformed ") + what + " '" + std::string(token) + "'");
    if (!std::isfinite(value)) fail(std::string(what) + " is NaN or infinite ('" + std::string(token) + "')");
    return value;
  }

  /// Resolves a 1-based (or negative, relative) OBJ index against the \p count elements seen so far.
  /// Positive indices are range-checked at the end, so forward references are accepted.
  std::int64_t parse_index(std::string_view token, std::size_t count, const char* what) const {
    std::int64_t value = 0;
    auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (ec != std::errc() || end != token.data() + token.size())
      fail(std::string("malformed ") + what + " index '" + std::string(token) + "'");
    if (value == 0) fail(std::string(what) + " index 0 is invalid (OBJ indices start at 1)");
    if (value < 0) {
      if (-value > static_cast<std::int64_t>(count))
        fail(std::string("relative ") + what + " index " + std::to_string(value) + " is out of range (only " +
             std::to_string(count) + " defined so far)");
      return static_cast<std::int64_t>(count) + value;
    }
    if (value > static_cast<std::int64_t>(kNone - 1)) fail(std::string(what) + " index " + std::to_string(value) + " is out of range");
    return value - 1;
  }

  void parse_line(const std::string& line) {
    tokenize(line, tokens_);
    if (tokens_.empty()) return;
    const std::string_view key = tokens_[0];
    if (key == "v") {
      if (tokens_.size() < 4) fail("vertex needs 3 coordinates");
      mesh_.points.emplace_back(parse_number(tokens_[1], "coordinate"), parse_number(tokens_[2], "coordinate"),
                                parse_number(tokens_[3], "coordinate"));
      for (std::size_t i = 4; i < tokens_.size(); ++i) parse_number(tokens_[i], "vertex value");
    } else if (key == "vt") {
      if (tokens_.size() < 2) fail("texture coordinate needs at least 1 value");
      const double u = parse_number(tokens_[1], "texture coordinate");
      const double v = tokens_.size() > 2 ? parse_number(tokens_[2], "texture coordinate") : 0.0;
      for (std::size_t i = 3; i < tokens_.size(); ++i) parse_number(tokens_[i], "texture coordinate");
      mesh_.uvs.emplace_back(u, v);
    } else if (key == "vn") {
      if (tokens_.size() < 4) fail("normal needs 3 components");
      for (std::size_t i = 1; i < tokens_.size(); ++i) parse_number(tokens_[i], "normal component");
      ++normal_count_;
    } else if (key == "f" || key == "fo") {
      parse_face();
    } else if (key == "g") {
      const std::string name = rest_of_line(line, "g");
      current_part_ = name.empty() ? "default" : name;
    } else if (key == "o") {
      const std::string name = rest_of_line(line, "o");
      current_part_ = name.empty() ? "default" : name;
    } else if (key == "usemtl") {
      const std::string name = rest_of_line(line, "usemtl");
      current_material_ = name.empty() ? kNone : mesh_.material_index(name);
    } else if (key == "mtllib") {
      add_material_libraries(rest_of_line(line, "mtllib"));
    } else if (key == "s" || key == "maplib" || key == "usemap" || key == "lod" || key == "shadow_obj" ||
               key == "trace_obj" || key == "bevel" || key == "c_interp" || key == "d_interp") {
      // Display attributes: irrelevant to geometry and UVs.
    } else {
      ++ignored_[std::string(key)];
    }
  }

  void parse_face() {
    const std::size_t n = tokens_.size() - 1;
    if (n < 3) fail("face needs at least 3 vertices, has " + std::to_string(n));
    face_points_.clear();
    face_uvs_.clear();
    for (std::size_t i = 1; i <= n; ++i) {
      const std::string_view corner = tokens_[i];
      const std::size_t s1 = corner.find('/');
      const std::string_view p = corner.substr(0, s1);
      std::string_view t, nrm;
      if (s1 != std::string_view::npos) {
        const std::size_t s2 = corner.find('/', s1 + 1);
        t = corner.substr(s1 + 1, s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1);
        if (s2 != std::string_view::npos) {
          nrm = corner.substr(s2 + 1);
          if (nrm.find('/') != std::string_view::npos) fail("malformed face corner '" + std::string(corner) + "'");
          if (nrm.empty()) fail("malformed face corner '" + std::string(corner) + "' (empty normal index)");
        }
      }
      if (p.empty()) fail("malformed face corner '" + std::string(corner) + "' (no position index)");
      face_points_.push_back(parse_index(p, mesh_.points.size(), "position"));
      if (!t.empty()) face_uvs_.push_back(parse_index(t, mesh_.uvs.size(), "texture coordinate"));
      if (!nrm.empty()) parse_index(nrm, normal_count_, "normal");
    }
    if (!face_uvs_.empty() && face_uvs_.size() != n) fail("face mixes corners with and without texture coordinates");

    corner_p_.assign(face_points_.begin(), face_points_.end());
    corner_t_.assign(face_uvs_.begin(), face_uvs_.end());
    mesh_.add_face(corner_p_.data(), face_uvs_.empty() ? nullptr : corner_t_.data(), static_cast<Index>(n),
                   mesh_.part_index(current_part_), current_material_);
    face_line_.push_back(line_);
  }

  void add_material_libraries(const std::string& rest) {
    if (rest.empty()) return;
    // A single file name may contain spaces; otherwise the statement lists several files.
    std::error_code ec;
    if (std::filesystem::exists(std::filesystem::path(source_dir_) / rest, ec) ||
        rest.find_first_of(" \t") == std::string::npos) {
      mesh_.material_libraries.push_back(rest);
      return;
    }
    std::vector<std::string_view> names;
    tokenize(rest, names);
    for (auto n : names) mesh_.material_libraries.emplace_back(n);
  }

  void finish() {
    // Range-check positive (possibly forward) references now that every element is known.
    for (std::size_t f = 0; f < mesh_.num_faces(); ++f) {
      for (Index c = mesh_.face_begin(f); c < mesh_.face_end(f); ++c) {
        line_ = face_line_[f];
        if (mesh_.corner_point[c] >= mesh_.points.size())
          fail("position index " + std::to_string(mesh_.corner_point[c] + 1ULL) + " is out of range (file has " +
               std::to_string(mesh_.points.size()) + " vertices)");
        if (mesh_.corner_uv[c] != kNone && mesh_.corner_uv[c] >= mesh_.uvs.size())
          fail("texture coordinate index " + std::to_string(mesh_.corner_uv[c] + 1ULL) + " is out of range (file has " +
               std::to_string(mesh_.uvs.size()) + " texture coordinates)");
      }
    }
    if (mesh_.num_faces() == 0) throw InputError(name_, "no faces: the file holds no polygon to work on");
    if (warnings_)
      for (const auto& [key, count] : ignored_)
        warnings_->push_back(name_ + ": ignored " + std::to_string(count) + " '" + key + "' statement" +
                             (count == 1 ? "" : "s"));
  }

  std::string name_, source_dir_;
  Warnings* warnings_;
  Mesh mesh_;
  long line_ = 0;
  std::size_t normal_count_ = 0;
  std::string current_part_ = "default";
  Index current_material_ = kNone;
  std::vector<std::string_view> tokens_;
  std::vector<std::int64_t> face_points_, face_uvs_;
  std::vector<Index> corner_p_, corner_t_;
  std::vector<long> face_line_;
  std::map<std::string, std::size_t> ignored_;
};

}  // namespace

Mesh read_obj_text(const std::string& text, const std::string& name, const std::string& source_dir,
                   Warnings* warnings) {
  return ObjParser(name, source_dir, warnings).parse(text);
}

Mesh read_obj(const std::string& path, Warnings* warnings) {
  const std::string text = read_file_bytes(path);
  return read_obj_text(text, path, std::filesystem::path(path).parent_path().string(), warnings);
}

}  // namespace simready::io
