// The core polygon mesh: shared *points* (positions) and per-corner *vertices* (point index + UV
// index), with a part (OBJ group/object, glTF node) and a material per face. Keeping UVs per corner
// is what lets UV seams survive every stage: a seam is two corners on one point with different UVs.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace simready {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

using Index = std::uint32_t;

/// Marks "no UV" on a corner and "no material" on a face.
inline constexpr Index kNone = std::numeric_limits<Index>::max();

/// Twice the signed area of the 2D triangle (a, b, c): positive when counter-clockwise.
inline double signed_area2(const Vec2& a, const Vec2& b, const Vec2& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

struct Mesh {
  std::vector<Vec3> points;  ///< positions, shared by corners
  std::vector<Vec2> uvs;     ///< texture coordinates (OBJ convention: v up, origin bottom-left)

  // Faces as polygons in compressed rows: face f owns corners [face_start[f], face_start[f+1]).
  std::vector<Index> face_start{0};
  std::vector<Index> corner_point;  ///< point index of every corner
  std::vector<Index> corner_uv;     ///< UV index of every corner, kNone when the face has no UVs

  std::vector<Index> face_part;      ///< index into part_names
  std::vector<Index> face_material;  ///< index into material_names, or kNone

  std::vector<std::string> part_names;
  std::vector<std::string> material_names;
  /// Material libraries as referenced by the source (OBJ `mtllib`), relative to source_dir.
  std::vector<std::string> material_libraries;
  /// Folder of the file the mesh was read from; material libraries and textures are relative to it.
  std::string source_dir;

  std::size_t num_faces() const { return face_start.size() - 1; }
  std::size_t num_corners() const { return corner_point.size(); }
  Index face_begin(std::size_t f) const { return face_start[f]; }
  Index face_end(std::size_t f) const { return face_start[f + 1]; }
  Index face_size(std::size_t f) const { return face_start[f + 1] - face_start[f]; }
  /// True when every corner of face f has a UV (faces have UVs on all corners or on none).
  bool face_has_uv(std::size_t f) const { return corner_uv[face_start[f]] != kNone; }

  /// Appends a face. \p uv may be null (face without UVs). \p material may be kNone.
  void add_face(const Index* point, const Index* uv, Index n, Index part, Index material);

  /// Index of the part with this name, added when new.
  Index part_index(const std::string& name);
  /// Index of the material with this name, added when new.
  Index material_index(const std::string& name);

  std::size_t num_triangles_after_triangulation() const;
};

/// Axis-aligned bounding box of the points referenced by faces (all points when \p referenced_only is false).
struct BoundingBox {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());
  bool empty() const { return !(min.x() <= max.x()); }
  Vec3 diagonal() const { return empty() ? Vec3::Zero() : Vec3(max - min); }
  void extend(const Vec3& p) { min = min.cwiseMin(p); max = max.cwiseMax(p); }
};
BoundingBox bounding_box(const Mesh& mesh, bool referenced_only = true);

/// Mean length of the distinct polygon edges of the faces of \p part (all parts when kNone);
/// 0 when there are none. The unit of the paper's RSD and the default remeshing length.
double average_edge_length(const Mesh& mesh, Index part = kNone);

/// Checks the structural invariants (index ranges, array sizes, all-or-none UVs per face).
/// \throw std::logic_error naming the first broken invariant. Used by readers and tests.
void validate_structure(const Mesh& mesh);

}  // namespace simready
