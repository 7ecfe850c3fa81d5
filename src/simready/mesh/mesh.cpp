#include "simready/mesh/mesh.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace simready {

void Mesh::add_face(const Index* point, const Index* uv, Index n, Index part, Index material) {
  corner_point.insert(corner_point.end(), point, point + n);
  if (uv)
    corner_uv.insert(corner_uv.end(), uv, uv + n);
  else
    corner_uv.insert(corner_uv.end(), n, kNone);
  face_start.push_back(static_cast<Index>(corner_point.size()));
  face_part.push_back(part);
  face_material.push_back(material);
}

Index Mesh::part_index(const std::string& name) {
  auto it = std::find(part_names.begin(), part_names.end(), name);
  if (it != part_names.end()) return static_cast<Index>(it - part_names.begin());
  part_names.push_back(name);
  return static_cast<Index>(part_names.size() - 1);
}

Index Mesh::material_index(const std::string& name) {
  auto it = std::find(material_names.begin(), material_names.end(), name);
  if (it != material_names.end()) return static_cast<Index>(it - material_names.begin());
  material_names.push_back(name);
  return static_cast<Index>(material_names.size() - 1);
}

std::size_t Mesh::num_triangles_after_triangulation() const {
  std::size_t n = 0;
  for (std::size_t f = 0; f < num_faces(); ++f) n += face_size(f) - 2;
  return n;
}

BoundingBox bounding_box(const Mesh& mesh, bool referenced_only) {
  BoundingBox box;
  if (referenced_only) {
    for (Index p : mesh.corner_point) box.extend(mesh.points[p]);
  } else {
    for (const Vec3& p : mesh.points) box.extend(p);
  }
  return box;
}

double average_edge_length(const Mesh& mesh, Index part) {
  std::vector<std::pair<Index, Index>> edges;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (part != kNone && mesh.face_part[f] != part) continue;
    for (Index c = mesh.face_begin(f); c < mesh.face_end(f); ++c) {
      const Index a = mesh.corner_point[c];
      const Index b = mesh.corner_point[c + 1 < mesh.face_end(f) ? c + 1 : mesh.face_begin(f)];
      if (a != b) edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  double sum = 0;
  for (const auto& [a, b] : edges) sum += (mesh.points[a] - mesh.points[b]).norm();
  return edges.empty() ? 0.0 : sum / static_cast<double>(edges.size());
}

void validate_structure(const Mesh& mesh) {
  auto fail = [](const std::string& what) { throw std::logic_error("mesh invariant broken: " + what); };
  if (mesh.face_start.empty() || mesh.face_start.front() != 0) fail("face_start must begin with 0");
  if (mesh.face_start.back() != mesh.corner_point.size()) fail("face_start must end at the corner count");
  if (mesh.corner_uv.size() != mesh.corner_point.size()) fail("corner_uv size differs from corner_point");
  const std::size_t nf = mesh.num_faces();
  if (mesh.face_part.size() != nf || mesh.face_material.size() != nf) fail("per-face arrays have wrong size");
  for (std::size_t f = 0; f < nf; ++f) {
    if (mesh.face_end(f) < mesh.face_begin(f) + 3) fail("face " + std::to_string(f) + " has fewer than 3 corners");
    if (mesh.face_part[f] >= mesh.part_names.size()) fail("face " + std::to_string(f) + " has no valid part");
    if (mesh.face_material[f] != kNone && mesh.face_material[f] >= mesh.material_names.size())
      fail("face " + std::to_string(f) + " has an invalid material");
    const bool has_uv = mesh.face_has_uv(f);
    for (Index c = mesh.face_begin(f); c < mesh.face_end(f); ++c) {
      if (mesh.corner_point[c] >= mesh.points.size()) fail("corner " + std::to_string(c) + " point out of range");
      if ((mesh.corner_uv[c] != kNone) != has_uv) fail("face " + std::to_string(f) + " mixes corners with and without UVs");
      if (has_uv && mesh.corner_uv[c] >= mesh.uvs.size()) fail("corner " + std::to_string(c) + " UV out of range");
    }
  }
}

}  // namespace simready
