// PLY reader. The header drives everything, so any element/property layout works: unknown
// elements and properties are skipped by their declared types. Counts from the header are checked
// against the bytes that are actually left before anything is reserved or read, so a hostile
// header can neither make us allocate absurd amounts nor read past the end of the file.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string_view>
#include <unordered_map>

namespace simready::io {
namespace {

enum class Scalar { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<Scalar> scalar_from_name(std::string_view name) {
  if (name == "char" || name == "int8") return Scalar::Int8;
  if (name == "uchar" || name == "uint8") return Scalar::UInt8;
  if (name == "short" || name == "int16") return Scalar::Int16;
  if (name == "ushort" || name == "uint16") return Scalar::UInt16;
  if (name == "int" || name == "int32") return Scalar::Int32;
  if (name == "uint" || name == "uint32") return Scalar::UInt32;
  if (name == "float" || name == "float32") return Scalar::Float32;
  if (name == "double" || name == "float64") return Scalar::Float64;
  return std::nullopt;
}

std::size_t scalar_size(Scalar type) {
  switch (type) {
    case Scalar::Int8:
    case Scalar::UInt8: return 1;
    case Scalar::Int16:
    case Scalar::UInt16: return 2;
    case Scalar::Int32:
    case Scalar::UInt32:
    case Scalar::Float32: return 4;
    case Scalar::Float64: return 8;
  }
  return 0;
}

bool is_integer(Scalar type) { return type != Scalar::Float32 && type != Scalar::Float64; }

/// Value range of an integer type, to reject ascii values the declared type cannot hold.
std::pair<double, double> integer_range(Scalar type) {
  switch (type) {
    case Scalar::Int8: return {-128.0, 127.0};
    case Scalar::UInt8: return {0.0, 255.0};
    case Scalar::Int16: return {-32768.0, 32767.0};
    case Scalar::UInt16: return {0.0, 65535.0};
    case Scalar::Int32: return {-2147483648.0, 2147483647.0};
    case Scalar::UInt32: return {0.0, 4294967295.0};
    default: return {-HUGE_VAL, HUGE_VAL};
  }
}

enum class Format { Ascii, BinaryLittleEndian, BinaryBigEndian };

/// What a property means to us; everything else is read (to stay in step) and dropped.
enum class Role { Ignore, X, Y, Z, U, V, FaceIndices, FaceTexcoord };

struct Property {
  std::string name;
  bool is_list = false;
  Scalar count_type = Scalar::UInt8;  // lists only
  Scalar value_type = Scalar::Float32;
  Role role = Role::Ignore;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  long header_line = 0;
};

struct Header {
  Format format = Format::Ascii;
  std::vector<Element> elements;
  std::size_t body_offset = 0;  ///< first byte after the end_header line
  long body_first_line = 0;     ///< line number of that byte (ascii error messages)
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

void split_tokens(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && !is_space(line[j])) ++j;
    tokens.push_back(line.substr(i, j - i));
    i = j;
  }
}

/// Whole-token number parse; from_chars rejects a leading '+', which some writers emit.
bool parse_number(std::string_view token, double& value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end;
}

bool parse_count(std::string_view token, std::uint64_t& value) {
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end;
}

Header parse_header(const std::string& path, const std::string& bytes) {
  Header header;
  std::vector<std::string_view> tokens;
  bool have_format = false;
  std::size_t pos = 0;
  long line_number = 0;
  while (true) {
    if (pos >= bytes.size()) throw InputError(path, line_number, "PLY header has no end_header line");
    std::size_t newline = bytes.find('\n', pos);
    if (newline == std::string::npos) newline = bytes.size();
    std::string_view line(bytes.data() + pos, newline - pos);
    pos = newline + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);

    if (line_number == 1) {
      if (line != "ply") throw InputError(path, 1, "not a PLY file: the first line must be 'ply'");
      continue;
    }
    split_tokens(line, tokens);
    if (tokens.empty()) continue;
    const std::string_view keyword = tokens[0];
    auto fail = [&](const std::string& problem) -> void { throw InputError(path, line_number, problem); };

    if (keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "format") {
      if (have_format) fail("second 'format' line in the PLY header");
      if (tokens.size() != 3) fail("malformed PLY format line (expected 'format <type> 1.0')");
      if (tokens[1] == "ascii")
        header.format = Format::Ascii;
      else if (tokens[1] == "binary_little_endian")
        header.format = Format::BinaryLittleEndian;
      else if (tokens[1] == "binary_big_endian")
        header.format = Format::BinaryBigEndian;
      else
        fail("unknown PLY format '" + std::string(tokens[1]) + "'");
      if (tokens[2] != "1.0" && tokens[2] != "1") fail("unsupported PLY version '" + std::string(tokens[2]) + "'");
      have_format = true;
    } else if (keyword == "element") {
      Element element;
      if (tokens.size() != 3 || !parse_count(tokens[2], element.count))
        fail("malformed PLY element line (expected 'element <name> <count>')");
      element.name = std::string(tokens[1]);
      element.header_line = line_number;
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty()) fail("PLY property declared before any element");
      Property property;
      if (tokens.size() >= 2 && tokens[1] == "list") {
        if (tokens.size() != 5) fail("malformed PLY list property (expected 'property list <count type> <type> <name>')");
        auto count_type = scalar_from_name(tokens[2]);
        auto value_type = scalar_from_name(tokens[3]);
        if (!count_type) fail("unknown PLY type '" + std::string(tokens[2]) + "'");
        if (!value_type) fail("unknown PLY type '" + std::string(tokens[3]) + "'");
        if (!is_integer(*count_type)) fail("PLY list count type must be an integer type");
        property.is_list = true;
        property.count_type = *count_type;
        property.value_type = *value_type;
        property.name = std::string(tokens[4]);
      } else {
        if (tokens.size() != 3) fail("malformed PLY property (expected 'property <type> <name>')");
        auto value_type = scalar_from_name(tokens[1]);
        if (!value_type) fail("unknown PLY type '" + std::string(tokens[1]) + "'");
        property.value_type = *value_type;
        property.name = std::string(tokens[2]);
      }
      header.elements.back().properties.push_back(std::move(property));
    } else if (keyword == "end_header") {
      if (!have_format) fail("PLY header has no format line");
      header.body_offset = std::min(pos, bytes.size());
      header.body_first_line = line_number + 1;
      return header;
    } else {
      fail("unknown PLY header keyword '" + std::string(keyword) + "'");
    }
  }
}

/// Ascii body: one element per line, values separated by blanks; errors carry the line number.
class AsciiSource {
 public:
  AsciiSource(const std::string& path, const std::string& bytes, const Header& header)
      : path_(path), text_(bytes), pos_(header.body_offset), line_(header.body_first_line - 1) {}

  void check_fits(const Element&) const {}  // each element is a line: running out is found while reading

  void begin_item(const Element& element, std::uint64_t item) {
    // Blank lines carry no element; skip them.
    while (true) {
      if (pos_ >= text_.size())
        throw InputError(path_, std::max(line_, 1L),
                         "file ends after " + std::to_string(item) + " of " + std::to_string(element.count) +
                             " '" + element.name + "' elements");
      std::size_t newline = text_.find('\n', pos_);
      if (newline == std::string::npos) newline = text_.size();
      ++line_;
      cursor_ = pos_;
      line_end_ = newline;
      pos_ = newline + 1;
      std::size_t i = cursor_;
      while (i < line_end_ && is_space(text_[i])) ++i;
      if (i < line_end_) break;
    }
    element_ = &element;
  }

  double read_value(Scalar type) {
    const std::string_view token = next_token();
    double value = 0;
    if (!parse_number(token, value)) fail("malformed number '" + std::string(token) + "'");
    if (is_integer(type)) {
      const auto [lo, hi] = integer_range(type);
      if (value != std::floor(value) || value < lo || value > hi)
        fail("'" + std::string(token) + "' is not a valid value for an integer property");
    }
    return value;
  }

  std::uint64_t read_count(Scalar count_type, Scalar, const Property& property) {
    const double count = read_value(count_type);
    if (count < 0) fail("negative list length for '" + property.name + "'");
    // Every value needs at least one character: a longer list cannot be on this line.
    if (count > static_cast<double>(line_end_ - cursor_))
      fail("list '" + property.name + "' declares " + std::to_string(static_cast<std::uint64_t>(count)) +
           " values but the line is shorter");
    return static_cast<std::uint64_t>(count);
  }

  void end_item() {
    while (cursor_ < line_end_ && is_space(text_[cursor_])) ++cursor_;
    if (cursor_ < line_end_) fail("more values on the line than element '" + element_->name + "' declares");
  }

  [[noreturn]] void fail(const std::string& problem) const { throw InputError(path_, line_, problem); }

  std::size_t remaining_bytes() const { return text_.size() - std::min(pos_, text_.size()); }

 private:
  std::string_view next_token() {
    while (cursor_ < line_end_ && is_space(text_[cursor_])) ++cursor_;
    if (cursor_ >= line_end_) fail("too few values on the line for element '" + element_->name + "'");
    const std::size_t start = cursor_;
    while (cursor_ < line_end_ && !is_space(text_[cursor_])) ++cursor_;
    return std::string_view(text_.data() + start, cursor_ - start);
  }

  const std::string& path_;
  const std::string& text_;
  std::size_t pos_;
  long line_;
  std::size_t cursor_ = 0, line_end_ = 0;
  const Element* element_ = nullptr;
};

/// Binary body in either byte order; every read is bounds-checked against the file size.
class BinarySource {
 public:
  BinarySource(const std::string& path, const std::string& bytes, const Header& header)
      : path_(path),
        data_(reinterpret_cast<const unsigned char*>(bytes.data())),
        size_(bytes.size()),
        pos_(header.body_offset),
        big_endian_(header.format == Format::BinaryBigEndian) {}

  /// Rejects an element whose smallest possible encoding already exceeds the bytes left.
  void check_fits(const Element& element) const {
    std::uint64_t min_size = 0;
    for (const Property& p : element.properties) min_size += scalar_size(p.is_list ? p.count_type : p.value_type);
    const std::uint64_t left = size_ - pos_;
    if (min_size > 0 && element.count > left / min_size) {
      const bool overflows = element.count > UINT64_MAX / min_size;
      throw InputError(path_, "truncated binary data: expected " +
                                  (overflows ? std::string("more than 2^64") : std::to_string(element.count * min_size)) +
                                  " bytes for " + std::to_string(element.count) + " '" + element.name +
                                  "' elements at byte " + std::to_string(pos_) + ", file ends at byte " +
                                  std::to_string(size_));
    }
  }

  void begin_item(const Element& element, std::uint64_t item) {
    element_ = &element;
    item_ = item;
  }

  double read_value(Scalar type) {
    const std::size_t n = scalar_size(type);
    need(n);
    std::uint64_t bits = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t shift = 8 * (big_endian_ ? n - 1 - i : i);
      bits |= static_cast<std::uint64_t>(data_[pos_ + i]) << shift;
    }
    pos_ += n;
    switch (type) {
      case Scalar::Int8: return static_cast<std::int8_t>(bits);
      case Scalar::UInt8: return static_cast<std::uint8_t>(bits);
      case Scalar::Int16: return static_cast<std::int16_t>(bits);
      case Scalar::UInt16: return static_cast<std::uint16_t>(bits);
      case Scalar::Int32: return static_cast<std::int32_t>(bits);
      case Scalar::UInt32: return static_cast<std::uint32_t>(bits);
      case Scalar::Float32: {
        const auto word = static_cast<std::uint32_t>(bits);
        float f;
        std::memcpy(&f, &word, sizeof f);
        return f;
      }
      case Scalar::Float64: {
        double d;
        std::memcpy(&d, &bits, sizeof d);
        return d;
      }
    }
    return 0;
  }

  std::uint64_t read_count(Scalar count_type, Scalar value_type, const Property& property) {
    const double count = read_value(count_type);
    if (count < 0) fail("negative list length for '" + property.name + "'");
    const auto n = static_cast<std::uint64_t>(count);
    const std::size_t value_size = scalar_size(value_type);
    if (n > (size_ - pos_) / value_size)
      fail("truncated binary data: list '" + property.name + "' needs " + std::to_string(n * value_size) +
           " bytes at byte " + std::to_string(pos_) + ", file ends at byte " + std::to_string(size_));
    return n;
  }

  void end_item() {}

  [[noreturn]] void fail(const std::string& problem) const {
    throw InputError(path_, "element '" + element_->name + "' #" + std::to_string(item_) + ": " + problem);
  }

  std::size_t remaining_bytes() const { return size_ - pos_; }

 private:
  void need(std::size_t n) {
    if (n > size_ - pos_)
      fail("truncated binary data: expected " + std::to_string(n) + " bytes at byte " + std::to_string(pos_) +
           ", file ends at byte " + std::to_string(size_));
  }

  const std::string& path_;
  const unsigned char* data_;
  std::size_t size_;
  std::size_t pos_;
  bool big_endian_;
  const Element* element_ = nullptr;
  std::uint64_t item_ = 0;
};

/// Everything the body yields, before it becomes a Mesh (faces may precede vertices in a file).
struct PlyContent {
  std::vector<Vec3> points;
  std::vector<Vec2> vertex_uvs;  ///< empty when the vertices have no UVs
  std::vector<Index> face_start{0};
  std::vector<Index> corners;
  std::vector<char> face_has_texcoord;
  std::vector<Vec2> corner_texcoords;  ///< aligned with corners; meaningful where the face has them
};

/// Assigns roles and checks that the elements we need are there with usable properties.
void assign_roles(const std::string& path, Header& header, Element*& vertex, Element*& face) {
  vertex = face = nullptr;
  for (Element& element : header.elements) {
    auto fail = [&](const std::string& problem) { throw InputError(path, element.header_line, problem); };
    auto find = [&](std::string_view name) -> Property* {
      for (Property& p : element.properties)
        if (p.name == name) return &p;
      return nullptr;
    };
    if (element.name == "vertex") {
      if (vertex) fail("second 'vertex' element in the PLY header");
      vertex = &element;
      const char* axes[] = {"x", "y", "z"};
      const Role roles[] = {Role::X, Role::Y, Role::Z};
      for (int a = 0; a < 3; ++a) {
        Property* p = find(axes[a]);
        if (!p) fail(std::string("PLY vertex element has no '") + axes[a] + "' property");
        if (p->is_list) fail(std::string("PLY vertex property '") + axes[a] + "' must not be a list");
        p->role = roles[a];
      }
      // The first complete pair of UV names wins; the spellings are all in use.
      const std::pair<const char*, const char*> uv_names[] = {
          {"u", "v"}, {"s", "t"}, {"texture_u", "texture_v"}, {"texture_s", "texture_t"}};
      for (const auto& [u_name, v_name] : uv_names) {
        Property* u = find(u_name);
        Property* v = find(v_name);
        if (u && v && !u->is_list && !v->is_list) {
          u->role = Role::U;
          v->role = Role::V;
          break;
        }
      }
    } else if (element.name == "face") {
      if (face) fail("second 'face' element in the PLY header");
      face = &element;
      Property* indices = find("vertex_indices");
      if (!indices) indices = find("vertex_index");
      if (!indices) fail("PLY face element has no 'vertex_indices' list");
      if (!indices->is_list) fail("PLY face property '" + indices->name + "' must be a list");
      indices->role = Role::FaceIndices;
      if (Property* texcoord = find("texcoord"); texcoord && texcoord->is_list) texcoord->role = Role::FaceTexcoord;
    }
  }
  if (!vertex) throw InputError(path, "PLY file has no vertex element");
  if (!face || face->count == 0) throw InputError(path, "no faces");
}

template <class Source>
void read_body(Source& source, const Header& header, const Element* vertex, const Element* face,
               PlyContent& out) {
  const std::uint64_t vertex_count = vertex->count;
  std::vector<double> list_values;
  for (const Element& element : header.elements) {
    if (element.properties.empty()) continue;  // occupies no bytes; a huge count must not loop
    source.check_fits(element);
    const bool is_vertex = &element == vertex;
    const bool is_face = &element == face;
    // Reserve no more than the remaining bytes could possibly hold.
    const std::uint64_t plausible = std::min<std::uint64_t>(element.count, source.remaining_bytes() / 2 + 1);
    if (is_vertex) {
      out.points.reserve(plausible);
      if (std::any_of(element.properties.begin(), element.properties.end(),
                      [](const Property& p) { return p.role == Role::U; }))
        out.vertex_uvs.reserve(plausible);
    }
    if (is_face) out.face_start.reserve(plausible + 1);

    for (std::uint64_t item = 0; item < element.count; ++item) {
      source.begin_item(element, item);
      Vec3 position = Vec3::Zero();
      Vec2 uv = Vec2::Zero();
      bool has_uv = false;
      const std::size_t face_corner_begin = out.corners.size();
      bool face_has_texcoord = false;
      for (const Property& property : element.properties) {
        if (!property.is_list) {
          const double value = source.read_value(property.value_type);
          switch (property.role) {
            case Role::X: position.x() = value; break;
            case Role::Y: position.y() = value; break;
            case Role::Z: position.z() = value; break;
            case Role::U: uv.x() = value; has_uv = true; break;
            case Role::V: uv.y() = value; break;
            default: break;
          }
          continue;
        }
        const std::uint64_t n = source.read_count(property.count_type, property.value_type, property);
        if (property.role == Role::FaceIndices) {
          if (n < 3) source.fail("face has " + std::to_string(n) + " vertices (at least 3 needed)");
          for (std::uint64_t k = 0; k < n; ++k) {
            const double index = source.read_value(property.value_type);
            if (!(index >= 0 && index < static_cast<double>(vertex_count) && index == std::floor(index)))
              source.fail("face vertex index " + std::to_string(static_cast<long long>(index)) +
                          " out of range (" + std::to_string(vertex_count) + " vertices)");
            out.corners.push_back(static_cast<Index>(index));
          }
        } else if (property.role == Role::FaceTexcoord) {
          list_values.resize(n);
          for (std::uint64_t k = 0; k < n; ++k) list_values[k] = source.read_value(property.value_type);
          face_has_texcoord = n > 0;
        } else {
          for (std::uint64_t k = 0; k < n; ++k) source.read_value(property.value_type);
        }
      }
      source.end_item();

      if (is_vertex) {
        if (!position.allFinite()) source.fail("vertex coordinate is NaN or infinite");
        out.points.push_back(position);
        if (has_uv) {
          if (!uv.allFinite()) source.fail("vertex texture coordinate is NaN or infinite");
          out.vertex_uvs.push_back(uv);
        }
      } else if (is_face) {
        const std::size_t face_size = out.corners.size() - face_corner_begin;
        if (face_size == 0) source.fail("face has no vertex indices");
        if (out.corners.size() >= kNone) source.fail("too many face corners for 32-bit indices");
        out.corner_texcoords.resize(out.corners.size(), Vec2::Zero());
        if (face_has_texcoord) {
          // MeshLab's convention: u0 v0 u1 v1 ... one pair per corner.
          if (list_values.size() != 2 * face_size)
            source.fail("texcoord list has " + std::to_string(list_values.size()) + " values, face has " +
                        std::to_string(face_size) + " corners (expected " + std::to_string(2 * face_size) + ")");
          for (std::size_t k = 0; k < face_size; ++k) {
            const Vec2 t(list_values[2 * k], list_values[2 * k + 1]);
            if (!t.allFinite()) source.fail("face texture coordinate is NaN or infinite");
            out.corner_texcoords[face_corner_begin + k] = t;
          }
        }
        out.face_has_texcoord.push_back(face_has_texcoord ? 1 : 0);
        out.face_start.push_back(static_cast<Index>(out.corners.size()));
      }
    }
  }
}

/// Hash of a UV's exact bit pattern, so identical per-corner UVs share one index like OBJ `vt`s.
struct UvKeyHash {
  std::size_t operator()(const std::pair<std::uint64_t, std::uint64_t>& k) const {
    return std::hash<std::uint64_t>()(k.first * 0x9E3779B97F4A7C15ULL ^ k.second);
  }
};

Mesh build_mesh(const std::string& path, PlyContent&& content) {
  Mesh mesh;
  mesh.source_dir = std::filesystem::path(path).parent_path().string();
  const Index part = mesh.part_index(std::filesystem::path(path).stem().string());
  const bool vertex_uvs = !content.vertex_uvs.empty();
  mesh.points = std::move(content.points);
  mesh.uvs = std::move(content.vertex_uvs);

  std::unordered_map<std::pair<std::uint64_t, std::uint64_t>, Index, UvKeyHash> uv_of_value;
  auto uv_index = [&](Vec2 uv) {
    uv = uv + Vec2::Zero();  // -0.0 becomes +0.0 so equal values share a key
    std::pair<std::uint64_t, std::uint64_t> key;
    std::memcpy(&key.first, &uv.x(), 8);
    std::memcpy(&key.second, &uv.y(), 8);
    auto [it, added] = uv_of_value.try_emplace(key, static_cast<Index>(mesh.uvs.size()));
    if (added) mesh.uvs.push_back(uv);
    return it->second;
  };

  const std::size_t face_count = content.face_start.size() - 1;
  mesh.face_start.reserve(face_count + 1);
  mesh.corner_point.reserve(content.corners.size());
  mesh.corner_uv.reserve(content.corners.size());
  std::vector<Index> uv;
  for (std::size_t f = 0; f < face_count; ++f) {
    const Index begin = content.face_start[f], end = content.face_start[f + 1];
    const Index* points = content.corners.data() + begin;
    const Index n = end - begin;
    const Index* uv_ptr = nullptr;
    if (content.face_has_texcoord[f]) {
      // Per-corner UVs win over per-vertex ones: they are the ones that can express seams.
      uv.clear();
      for (Index c = begin; c < end; ++c) uv.push_back(uv_index(content.corner_texcoords[c]));
      uv_ptr = uv.data();
    } else if (vertex_uvs) {
      uv_ptr = points;  // per-vertex UV: the UV index is the point index
    }
    mesh.add_face(points, uv_ptr, n, part, kNone);
  }
  return mesh;
}

}  // namespace

Mesh read_ply(const std::string& path, Warnings* warnings) {
  const std::string bytes = read_file_bytes(path);
  Header header = parse_header(path, bytes);
  Element* vertex = nullptr;
  Element* face = nullptr;
  assign_roles(path, header, vertex, face);
  if (warnings)
    for (const Element& element : header.elements)
      if (element.name == "tristrips" && element.count > 0)
        warnings->push_back(path + ": PLY 'tristrips' element ignored (only 'face' is read)");

  if (vertex->count >= kNone) throw InputError(path, "too many vertices for 32-bit indices");
  PlyContent content;
  if (header.format == Format::Ascii) {
    AsciiSource source(path, bytes, header);
    read_body(source, header, vertex, face, content);
  } else {
    BinarySource source(path, bytes, header);
    read_body(source, header, vertex, face, content);
  }
  return build_mesh(path, std::move(content));
}

}  // namespace simready::io
