// Binary little-endian PLY writer. Positions are doubles so nothing is lost; UVs go into a
// per-face `texcoord` list (MeshLab's convention, floats) because per-vertex UVs cannot express a
// seam. Faces without UVs get an empty list.
#include "simready/io/write_mesh.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

namespace simready::io {
namespace {

/// Appends little-endian bytes whatever the host byte order.
class LittleEndianBuffer {
 public:
  void put_u8(std::uint8_t v) { bytes_.push_back(static_cast<char>(v)); }
  void put_u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes_.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
  }
  void put_f32(float v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    put_u32(bits);
  }
  void put_f64(double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    for (int i = 0; i < 8; ++i) bytes_.push_back(static_cast<char>((bits >> (8 * i)) & 0xFF));
  }
  /// Writes out in chunks so a large mesh never needs its whole file in memory.
  void flush_if_large(std::ostream& out) {
    if (bytes_.size() >= (1u << 20)) flush(out);
  }
  void flush(std::ostream& out) {
    out.write(bytes_.data(), static_cast<std::streamsize>(bytes_.size()));
    bytes_.clear();
  }

 private:
  std::string bytes_;
};

void write_ply_stream(const Mesh& mesh, std::ostream& out) {
  const std::size_t face_count = mesh.num_faces();
  bool any_uv = false;
  Index largest_face = 0;
  for (std::size_t f = 0; f < face_count; ++f) {
    any_uv = any_uv || mesh.face_has_uv(f);
    largest_face = std::max(largest_face, mesh.face_size(f));
  }
  // uchar list lengths cover every ordinary mesh; a 256+ corner polygon needs uint ones. A uchar
  // texcoord length holds 2 per corner, so its limit is half as many corners.
  const bool wide_counts = largest_face > (any_uv ? 127u : 255u);
  const bool wide_indices = mesh.points.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max());
  const char* count_type = wide_counts ? "uint" : "uchar";

  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by simready\n";
  header += "element vertex " + std::to_string(mesh.points.size()) + "\n";
  header += "property double x\nproperty double y\nproperty double z\n";
  header += "element face " + std::to_string(face_count) + "\n";
  header += std::string("property list ") + count_type + (wide_indices ? " uint" : " int") + " vertex_indices\n";
  if (any_uv) header += std::string("property list ") + count_type + " float texcoord\n";
  header += "end_header\n";
  out.write(header.data(), static_cast<std::streamsize>(header.size()));

  LittleEndianBuffer buffer;
  auto put_count = [&](std::uint32_t n) {
    if (wide_counts)
      buffer.put_u32(n);
    else
      buffer.put_u8(static_cast<std::uint8_t>(n));
  };
  for (const Vec3& p : mesh.points) {
    buffer.put_f64(p.x());
    buffer.put_f64(p.y());
    buffer.put_f64(p.z());
    buffer.flush_if_large(out);
  }
  for (std::size_t f = 0; f < face_count; ++f) {
    put_count(mesh.face_size(f));
    for (Index c = mesh.face_begin(f); c < mesh.face_end(f); ++c) buffer.put_u32(mesh.corner_point[c]);
    if (any_uv) {
      if (mesh.face_has_uv(f)) {
        put_count(2 * mesh.face_size(f));
        for (Index c = mesh.face_begin(f); c < mesh.face_end(f); ++c) {
          const Vec2& uv = mesh.uvs[mesh.corner_uv[c]];
          buffer.put_f32(static_cast<float>(uv.x()));
          buffer.put_f32(static_cast<float>(uv.y()));
        }
      } else {
        put_count(0);
      }
    }
    buffer.flush_if_large(out);
  }
  buffer.flush(out);
}

}  // namespace

void write_ply(const Mesh& mesh, const std::string& path) {
  write_atomically(path, [&](std::ostream& out) { write_ply_stream(mesh, out); });
}

}  // namespace simready::io
