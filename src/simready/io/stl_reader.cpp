// STL reader, ascii and binary. Binary files may also start with "solid" (many exporters write it
// into the 80-byte header), so the size formula 84 + 50 n decides first and the text check second.
// STL stores every triangle with its own three corners; exact welding afterwards restores the
// shared points the analysis needs to see connectivity.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/weld.hpp"

#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string_view>

namespace simready::io {
namespace {

constexpr std::size_t kBinaryHeaderSize = 84;  // 80-byte header + uint32 triangle count
constexpr std::size_t kBinaryTriangleSize = 50;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

std::uint32_t read_le32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

float read_le_float(const unsigned char* p) {
  const std::uint32_t bits = read_le32(p);
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

std::string file_stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

/// Text check on the start of the file: binary data (the triangle count, floats) has control bytes.
bool looks_like_text(const std::string& bytes) {
  const std::size_t n = std::min<std::size_t>(bytes.size(), 512);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(bytes[i]);
    if (c < 0x20 && !is_space(static_cast<char>(c))) return false;
  }
  return true;
}

bool starts_with_solid(const std::string& bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && is_space(bytes[i])) ++i;
  return bytes.size() - i >= 5 && iequals(std::string_view(bytes).substr(i, 5), "solid");
}

Mesh new_mesh(const std::string& path) {
  Mesh mesh;
  mesh.source_dir = std::filesystem::path(path).parent_path().string();
  return mesh;
}

Mesh finish(const std::string& path, Mesh&& mesh) {
  if (mesh.num_faces() == 0) throw InputError(path, "no faces");
  weld_points(mesh, 0.0);
  return std::move(mesh);
}

Mesh read_binary(const std::string& path, const std::string& bytes, Warnings* warnings) {
  if (bytes.size() < kBinaryHeaderSize)
    throw InputError(path, "not a valid STL file: " + std::to_string(bytes.size()) +
                               " bytes is too small for a binary STL (at least 84) and it is not ascii STL");
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::uint64_t triangles = read_le32(data + 80);
  const std::uint64_t expected = kBinaryHeaderSize + kBinaryTriangleSize * triangles;
  if (bytes.size() < expected)
    throw InputError(path, "truncated binary STL: the header declares " + std::to_string(triangles) +
                               " triangles, which need " + std::to_string(expected) + " bytes, but the file has " +
                               std::to_string(bytes.size()) + " bytes");
  if (bytes.size() > expected && warnings)
    warnings->push_back(path + ": " + std::to_string(bytes.size() - expected) +
                        " bytes after the last binary STL triangle ignored");

  Mesh mesh = new_mesh(path);
  const Index part = mesh.part_index(file_stem(path));
  mesh.points.reserve(3 * triangles);
  mesh.corner_point.reserve(3 * triangles);
  mesh.corner_uv.reserve(3 * triangles);
  mesh.face_start.reserve(triangles + 1);
  mesh.face_part.reserve(triangles);
  mesh.face_material.reserve(triangles);
  for (std::uint64_t t = 0; t < triangles; ++t) {
    // Skip the facet normal (12 bytes): normals are recomputed from the geometry.
    const unsigned char* corner = data + kBinaryHeaderSize + kBinaryTriangleSize * t + 12;
    Index ids[3];
    for (int k = 0; k < 3; ++k, corner += 12) {
      const Vec3 p(read_le_float(corner), read_le_float(corner + 4), read_le_float(corner + 8));
      if (!p.allFinite())
        throw InputError(path, "triangle " + std::to_string(t) + " has a NaN or infinite vertex coordinate");
      ids[k] = static_cast<Index>(mesh.points.size());
      mesh.points.push_back(p);
    }
    mesh.add_face(ids, nullptr, 3, part, kNone);
  }
  return finish(path, std::move(mesh));
}

/// Whitespace tokens with their line numbers, for the ascii grammar.
class Tokens {
 public:
  explicit Tokens(const std::string& text) : text_(text) {}

  /// Next token, empty at the end of the file.
  std::string_view next() {
    const long line_before = line_;
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    // At the end, errors should point at the last line with content, not past trailing newlines.
    if (pos_ >= text_.size()) line_ = line_before;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return std::string_view(text_).substr(start, pos_ - start);
  }

  /// The rest of the current line, trimmed (solid names may contain spaces).
  std::string rest_of_line() {
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string::npos) end = text_.size();
    std::size_t begin = pos_;
    pos_ = end;
    while (begin < end && is_space(text_[begin])) ++begin;
    while (end > begin && is_space(text_[end - 1])) --end;
    return text_.substr(begin, end - begin);
  }

  long line() const { return line_; }

 private:
  const std::string& text_;
  std::size_t pos_ = 0;
  long line_ = 1;
};

class AsciiStlParser {
 public:
  AsciiStlParser(const std::string& path, const std::string& text) : path_(path), tokens_(text) {}

  Mesh parse(Warnings* warnings) {
    Mesh mesh = new_mesh(path_);
    std::string_view token = tokens_.next();
    while (true) {
      if (!iequals(token, "solid")) fail("expected 'solid', found '" + std::string(token) + "'");
      std::string name = tokens_.rest_of_line();
      const Index part = mesh.part_index(name.empty() ? file_stem(path_) : name);
      bool closed = false;
      while (true) {
        token = tokens_.next();
        if (token.empty()) break;
        if (iequals(token, "endsolid")) {
          tokens_.rest_of_line();  // the repeated name, if any
          closed = true;
          break;
        }
        if (!iequals(token, "facet")) fail("expected 'facet' or 'endsolid', found '" + std::string(token) + "'");
        read_facet(mesh, part);
      }
      if (!closed) {
        if (warnings) warnings->push_back(path_ + ": ascii STL ends without 'endsolid'");
        break;
      }
      // Some exporters concatenate several solids in one file; each becomes a part.
      token = tokens_.next();
      if (token.empty()) break;
    }
    return mesh;
  }

 private:
  void read_facet(Mesh& mesh, Index part) {
    std::string_view token = next_required("facet");
    if (iequals(token, "normal")) {
      // Parsed only to keep the grammar honest; degenerate facets often carry NaN normals, so
      // their values are not checked.
      for (int k = 0; k < 3; ++k) read_number();
      token = next_required("facet");
    }
    expect(token, "outer");
    expect(next_required("facet"), "loop");
    corners_.clear();
    while (true) {
      token = next_required("facet");
      if (iequals(token, "endloop")) break;
      expect(token, "vertex");
      const long line = tokens_.line();
      Vec3 p;
      for (int k = 0; k < 3; ++k) p[k] = read_number();
      if (!p.allFinite()) throw InputError(path_, line, "vertex coordinate is NaN or infinite");
      corners_.push_back(static_cast<Index>(mesh.points.size()));
      mesh.points.push_back(p);
    }
    if (corners_.size() < 3)
      fail("facet has " + std::to_string(corners_.size()) + " vertices (at least 3 needed)");
    expect(next_required("facet"), "endfacet");
    mesh.add_face(corners_.data(), nullptr, static_cast<Index>(corners_.size()), part, kNone);
  }

  double read_number() {
    std::string_view token = next_required("facet");
    if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);  // from_chars rejects '+'
    double value = 0;
    const char* end = token.data() + token.size();
    auto [ptr, ec] = std::from_chars(token.data(), end, value);
    if (ec != std::errc() || ptr != end) fail("malformed number '" + std::string(token) + "'");
    return value;
  }

  std::string_view next_required(const char* inside) {
    std::string_view token = tokens_.next();
    if (token.empty()) fail(std::string("file ends inside a ") + inside);
    return token;
  }

  void expect(std::string_view token, const char* keyword) {
    if (!iequals(token, keyword)) fail("expected '" + std::string(keyword) + "', found '" + std::string(token) + "'");
  }

  [[noreturn]] void fail(const std::string& problem) const { throw InputError(path_, tokens_.line(), problem); }

  const std::string& path_;
  Tokens tokens_;
  std::vector<Index> corners_;
};

}  // namespace

Mesh read_stl(const std::string& path, Warnings* warnings) {
  const std::string bytes = read_file_bytes(path);
  bool binary_size_matches = false;
  if (bytes.size() >= kBinaryHeaderSize) {
    const std::uint64_t triangles = read_le32(reinterpret_cast<const unsigned char*>(bytes.data()) + 80);
    binary_size_matches = bytes.size() == kBinaryHeaderSize + kBinaryTriangleSize * triangles;
  }
  if (!binary_size_matches && starts_with_solid(bytes) && looks_like_text(bytes))
    return finish(path, AsciiStlParser(path, bytes).parse(warnings));
  return read_binary(path, bytes, warnings);
}

}  // namespace simready::io
