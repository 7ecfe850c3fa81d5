#include "simready/io/write_mesh.hpp"

#include <algorithm>
#include <charconv>
#include <numeric>
#include <ostream>

namespace simready::io {
namespace {

/// Shortest decimal text that reads back to exactly the same double.
void put_number(std::ostream& out, double value) {
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.write(buffer, end - buffer);
}

}  // namespace

void write_obj(const Mesh& mesh, std::ostream& out) {
  out << "# simready " << SIMREADY_VERSION << "\n";
  for (const std::string& lib : mesh.material_libraries) out << "mtllib " << lib << "\n";
  for (const Vec3& p : mesh.points) {
    out << "v ";
    put_number(out, p.x());
    out << ' ';
    put_number(out, p.y());
    out << ' ';
    put_number(out, p.z());
    out << '\n';
  }
  for (const Vec2& t : mesh.uvs) {
    out << "vt ";
    put_number(out, t.x());
    out << ' ';
    put_number(out, t.y());
    out << '\n';
  }
  // One group per part, in part order; faces keep their relative order inside a part.
  std::vector<Index> order(mesh.num_faces());
  std::iota(order.begin(), order.end(), Index{0});
  std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return mesh.face_part[a] < mesh.face_part[b]; });
  Index part = kNone, material = kNone;
  bool material_set = false;
  for (Index f : order) {
    if (mesh.face_part[f] != part) {
      part = mesh.face_part[f];
      out << "g " << mesh.part_names[part] << '\n';
      material_set = false;
    }
    if (!material_set || mesh.face_material[f] != material) {
      material = mesh.face_material[f];
      material_set = true;
      if (material != kNone) out << "usemtl " << mesh.material_names[material] << '\n';
    }
    out << 'f';
    for (Index c = mesh.face_begin(f); c < mesh.face_end(f); ++c) {
      out << ' ' << (mesh.corner_point[c] + 1);
      if (mesh.corner_uv[c] != kNone) out << '/' << (mesh.corner_uv[c] + 1);
    }
    out << '\n';
  }
}

void write_obj(const Mesh& mesh, const std::string& path) {
  write_atomically(path, [&](std::ostream& out) { write_obj(mesh, out); });
}

}  // namespace simready::io
