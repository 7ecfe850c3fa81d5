// OFF reader (Geomview's Object File Format and its [ST][C][N]OFF variants). Read line by line:
// a vertex or a face per line, which is what every writer does and what lets extra per-vertex
// values (normals, colours) and per-face colours be ignored without knowing their count.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string_view>

namespace simready::io {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/// Splits a line into tokens, ignoring everything from `#` on.
void split_tokens(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    if (i >= line.size() || line[i] == '#') break;
    std::size_t j = i;
    while (j < line.size() && !is_space(line[j]) && line[j] != '#') ++j;
    tokens.push_back(line.substr(i, j - i));
    i = j;
  }
}

/// Whole-token parses; from_chars rejects a leading '+', which some writers emit.
template <class T>
bool parse_whole(std::string_view token, T& value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end;
}

/// Header flags of the [ST][C][N][4][n]OFF family.
struct OffVariant {
  bool texture = false;  // ST: per-vertex s t, last on the vertex line
  bool four_d = false;   // 4: homogeneous coordinates
  bool n_dimensional = false;
};

bool parse_variant(std::string_view token, OffVariant& variant) {
  auto take = [&](std::string_view prefix) {
    if (token.substr(0, prefix.size()) != prefix) return false;
    token.remove_prefix(prefix.size());
    return true;
  };
  variant.texture = take("ST");
  take("C");
  take("N");
  variant.four_d = take("4");
  variant.n_dimensional = take("n");
  return token == "OFF";
}

class OffParser {
 public:
  OffParser(const std::string& path, const std::string& text) : path_(path), text_(text) {}

  Mesh parse() {
    if (text_.find('\0') != std::string::npos) fail_at(0, "binary data (NUL byte) in a text OFF file");
    if (!next_line()) throw InputError(path_, "empty OFF file");

    // Header, possibly sharing its line with the counts ("OFF 8 6 12").
    OffVariant variant;
    std::size_t first_count = 0;
    if (parse_variant(tokens_[0], variant)) {
      if (variant.four_d || variant.n_dimensional) fail("only 3D OFF files are supported ('" + std::string(tokens_[0]) + "')");
      if (tokens_.size() > 1 && tokens_[1] == "BINARY") fail("binary OFF is not supported");
      if (tokens_.size() > 1) {
        first_count = 1;
      } else if (!next_line()) {
        fail("file ends before the vertex and face counts");
      }
    } else {
      double number;
      if (!parse_whole(tokens_[0], number))
        fail("not an OFF file: unknown header '" + std::string(tokens_[0]) + "'");
      // No header keyword: some writers start directly with the counts.
    }
    std::uint64_t vertex_count = 0, face_count = 0;
    if (tokens_.size() < first_count + 2) fail("expected the counts 'vertices faces [edges]'");
    if (!parse_whole(tokens_[first_count], vertex_count) || !parse_whole(tokens_[first_count + 1], face_count))
      fail("malformed counts '" + std::string(tokens_[first_count]) + " " + std::string(tokens_[first_count + 1]) +
           "' (expected non-negative integers)");
    if (vertex_count >= kNone) fail("too many vertices for 32-bit indices");

    Mesh mesh;
    mesh.source_dir = std::filesystem::path(path_).parent_path().string();
    const Index part = mesh.part_index(std::filesystem::path(path_).stem().string());
    // Counts come from the file: reserve only what the remaining bytes could hold.
    const std::uint64_t remaining = text_.size() - std::min(pos_, text_.size());
    mesh.points.reserve(std::min<std::uint64_t>(vertex_count, remaining / 6 + 1));
    if (variant.texture) mesh.uvs.reserve(mesh.points.capacity());

    for (std::uint64_t v = 0; v < vertex_count; ++v) {
      if (!next_line())
        fail("file ends after " + std::to_string(v) + " of " + std::to_string(vertex_count) + " vertices");
      if (tokens_.size() < 3) fail("vertex needs x y z, the line has " + std::to_string(tokens_.size()) + " values");
      Vec3 p;
      for (int k = 0; k < 3; ++k) p[k] = number(tokens_[k]);
      if (!p.allFinite()) fail("vertex coordinate is NaN or infinite");
      mesh.points.push_back(p);
      if (variant.texture) {
        // s t come last, after the optional normal and colour (whose component count varies).
        if (tokens_.size() < 5) fail("STOFF vertex needs texture coordinates after x y z");
        const Vec2 uv(number(tokens_[tokens_.size() - 2]), number(tokens_[tokens_.size() - 1]));
        if (!uv.allFinite()) fail("texture coordinate is NaN or infinite");
        mesh.uvs.push_back(uv);
      }
    }

    if (face_count == 0) throw InputError(path_, "no faces");
    std::vector<Index> corners;
    for (std::uint64_t f = 0; f < face_count; ++f) {
      if (!next_line()) fail("file ends after " + std::to_string(f) + " of " + std::to_string(face_count) + " faces");
      std::uint64_t n = 0;
      if (!parse_whole(tokens_[0], n)) fail("malformed face vertex count '" + std::string(tokens_[0]) + "'");
      if (n < 3) fail("face has " + std::to_string(n) + " vertices (at least 3 needed)");
      if (tokens_.size() - 1 < n)
        fail("face declares " + std::to_string(n) + " vertices but the line has " +
             std::to_string(tokens_.size() - 1) + " indices");
      corners.clear();
      for (std::uint64_t k = 1; k <= n; ++k) {
        long long index = 0;
        if (!parse_whole(tokens_[k], index)) fail("malformed vertex index '" + std::string(tokens_[k]) + "'");
        if (index < 0 || static_cast<std::uint64_t>(index) >= vertex_count)
          fail("vertex index " + std::to_string(index) + " out of range (" + std::to_string(vertex_count) +
               " vertices)");
        corners.push_back(static_cast<Index>(index));
      }
      // Tokens after the indices are a per-face colour: ignored.
      if (mesh.num_corners() + n >= kNone) fail("too many face corners for 32-bit indices");
      mesh.add_face(corners.data(), variant.texture ? corners.data() : nullptr, static_cast<Index>(n), part, kNone);
    }
    return mesh;
  }

 private:
  /// Advances to the next line with content; false at the end of the file.
  bool next_line() {
    while (pos_ < text_.size()) {
      std::size_t newline = text_.find('\n', pos_);
      if (newline == std::string::npos) newline = text_.size();
      ++line_;
      split_tokens(std::string_view(text_).substr(pos_, newline - pos_), tokens_);
      pos_ = newline + 1;
      if (!tokens_.empty()) return true;
    }
    return false;
  }

  double number(std::string_view token) const {
    double value = 0;
    if (!parse_whole(token, value)) fail("malformed number '" + std::string(token) + "'");
    return value;
  }

  [[noreturn]] void fail(const std::string& problem) const { fail_at(line_, problem); }
  [[noreturn]] void fail_at(long line, const std::string& problem) const {
    if (line > 0) throw InputError(path_, line, problem);
    throw InputError(path_, problem);
  }

  const std::string& path_;
  const std::string& text_;
  std::size_t pos_ = 0;
  long line_ = 0;
  std::vector<std::string_view> tokens_;
};

}  // namespace

Mesh read_off(const std::string& path, Warnings*) {
  const std::string text = read_file_bytes(path);
  return OffParser(path, text).parse();
}

}  // namespace simready::io
