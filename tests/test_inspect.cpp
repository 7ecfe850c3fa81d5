// inspect() on hand-made meshes whose defect counts are known by construction.
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/inspect.hpp"
#include "simready/mesh/triangulate.hpp"
#include "simready/mesh/weld.hpp"
#include "test_support.hpp"

#include <cmath>
#include <sstream>

using simready::InspectReport;
using simready::Mesh;
namespace io = simready::io;

namespace {

const char* kCubePoints =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n";
// Outward-facing quads of the unit cube.
const char* kCubeFaces[6] = {"f 1 4 3 2\n", "f 5 6 7 8\n", "f 1 2 6 5\n", "f 2 3 7 6\n", "f 3 4 8 7\n", "f 4 1 5 8\n"};

std::string cube(int skip_face = -1) {
  std::string s = kCubePoints;
  for (int i = 0; i < 6; ++i)
    if (i != skip_face) s += kCubeFaces[i];
  return s;
}

InspectReport inspect_text(const std::string& text) {
  return simready::inspect(io::read_obj_text(text, "test.obj"), "test.obj");
}

/// Latitude-longitude sphere whose UV atlas is one chart cut along the meridian at u = 0 = 1.
/// Positions are shared along the cut, UVs are not: exactly one seam curve of \p rings edges.
std::string uv_sphere(int segments, int rings) {
  std::ostringstream s;
  s.precision(17);
  const double pi = std::acos(-1.0);
  s << "v 0 0 1\n";  // north pole: point 1
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double theta = pi * i / rings, phi = 2 * pi * j / segments;
      s << "v " << std::sin(theta) * std::cos(phi) << ' ' << std::sin(theta) * std::sin(phi) << ' ' << std::cos(theta) << "\n";
    }
  s << "v 0 0 -1\n";  // south pole
  // UV grid with segments+1 columns: column `segments` duplicates column 0 at u = 1.
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j <= segments; ++j) s << "vt " << double(j) / segments << ' ' << 1.0 - double(i) / rings << "\n";
  const int south = 2 + (rings - 1) * segments;
  auto point = [&](int i, int j) { return i == 0 ? 1 : i == rings ? south : 2 + (i - 1) * segments + (j % segments); };
  auto uv = [&](int i, int j) { return 1 + i * (segments + 1) + j; };
  // Pole corners share one UV per pole so that only the meridian is a seam.
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      if (i == 0) {
        s << "f " << point(0, 0) << '/' << uv(0, 0) << ' ' << point(1, j) << '/' << uv(1, j) << ' ' << point(1, j + 1) << '/'
          << uv(1, j + 1) << "\n";
      } else if (i + 1 == rings) {
        s << "f " << point(i, j) << '/' << uv(i, j) << ' ' << point(rings, 0) << '/' << uv(rings, 0) << ' ' << point(i, j + 1)
          << '/' << uv(i, j + 1) << "\n";
      } else {
        s << "f " << point(i, j) << '/' << uv(i, j) << ' ' << point(i + 1, j) << '/' << uv(i + 1, j) << ' ' << point(i + 1, j + 1)
          << '/' << uv(i + 1, j + 1) << ' ' << point(i, j + 1) << '/' << uv(i, j + 1) << "\n";
      }
    }
  return s.str();
}

}  // namespace

TEST(Inspect, ClosedCube) {
  const InspectReport r = inspect_text(cube());
  const auto& t = r.total.topology;
  EXPECT_EQ(r.total.points, 8u);
  EXPECT_EQ(r.total.faces, 6u);
  EXPECT_EQ(r.total.quads, 6u);
  EXPECT_EQ(r.total.triangles, 12u);
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.edges, 18u);  // 12 cube edges + 6 quad diagonals
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_EQ(t.boundary_loops, 0u);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.non_manifold_vertices, 0u);
  EXPECT_EQ(t.inconsistent_edges, 0u);
  EXPECT_EQ(t.euler_characteristic, 2);
  ASSERT_TRUE(t.genus.has_value());
  EXPECT_EQ(*t.genus, 0);
  EXPECT_EQ(r.total.self_intersecting_pairs, 0u);
  EXPECT_EQ(r.total.degenerate_triangles, 0u);
  EXPECT_EQ(r.total.duplicate_faces, 0u);
  EXPECT_DOUBLE_EQ(r.total.average_edge_length, 1.0);
  EXPECT_DOUBLE_EQ(r.total.bbox.diagonal().norm(), std::sqrt(3.0));
  ASSERT_EQ(r.parts.size(), 1u);
}

TEST(Inspect, CubeWithAHole) {
  const InspectReport r = inspect_text(cube(/*skip_face=*/1));
  const auto& t = r.total.topology;
  EXPECT_EQ(t.boundary_edges, 4u);
  EXPECT_EQ(t.boundary_loops, 1u);
  EXPECT_EQ(t.euler_characteristic, 1);
  ASSERT_TRUE(t.genus.has_value());
  EXPECT_EQ(*t.genus, 0);
  EXPECT_EQ(r.total.welded_boundary_loops, 1u);
}

TEST(Inspect, FinMakesANonManifoldEdge) {
  // A triangle hanging off the cube edge 1-2 (y = 0, z = 0), pointing outwards.
  const InspectReport r = inspect_text(cube() + "v 0.5 -1 -1\nf 1 2 9\n");
  const auto& t = r.total.topology;
  EXPECT_EQ(t.non_manifold_edges, 1u);
  EXPECT_EQ(t.non_manifold_vertices, 0u);
  EXPECT_EQ(t.boundary_edges, 2u);
  EXPECT_FALSE(t.genus.has_value());
  EXPECT_EQ(r.total.self_intersecting_pairs, 0u);
}

TEST(Inspect, BowTieVertex) {
  const InspectReport r = inspect_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv -1 0 0\nv -1 -1 0\nf 1 2 3\nf 1 4 5\n");
  const auto& t = r.total.topology;
  EXPECT_EQ(t.non_manifold_vertices, 1u);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.boundary_edges, 6u);
  EXPECT_EQ(t.boundary_loops, 2u);
  EXPECT_EQ(t.components, 1u);
  EXPECT_FALSE(t.genus.has_value());
}

TEST(Inspect, TwoCrossingTriangles) {
  const std::string tris = "v 0 0 0\nv 2 0 0\nv 0 2 0\nv 0.5 0.5 -1\nv 0.5 0.5 1\nv 3 3 0\n";
  const InspectReport same = inspect_text(tris + "f 1 2 3\nf 4 5 6\n");
  EXPECT_EQ(same.total.self_intersecting_pairs, 1u);
  EXPECT_EQ(same.total.intersecting_pairs_with_other_parts, 0u);
  EXPECT_EQ(same.total.topology.components, 2u);
  const InspectReport split = inspect_text(tris + "g a\nf 1 2 3\ng b\nf 4 5 6\n");
  EXPECT_EQ(split.total.self_intersecting_pairs, 0u);
  EXPECT_EQ(split.total.intersecting_pairs_with_other_parts, 1u);
  ASSERT_EQ(split.parts.size(), 2u);
  EXPECT_EQ(split.parts[0].intersecting_pairs_with_other_parts, 1u);
  EXPECT_EQ(split.parts[1].self_intersecting_pairs, 0u);
  // Moved clear of each other, they no longer intersect.
  const InspectReport apart = inspect_text(tris + "v 5 5 -1\nv 5 5 1\nf 1 2 3\nf 7 8 6\n");
  EXPECT_EQ(apart.total.self_intersecting_pairs, 0u);
}

TEST(Inspect, AdjacentTrianglesDoNotCountAsIntersecting) {
  // A folded pair sharing an edge and a fan sharing one point; then a true overlap across an edge.
  const InspectReport fold = inspect_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv -1 -1 0.5\nf 1 2 3\nf 2 1 4\nf 1 5 3\n");
  EXPECT_EQ(fold.total.self_intersecting_pairs, 0u);
  const InspectReport overlap = inspect_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0.2 0.5 0\nf 1 2 3\nf 1 2 4\n");
  EXPECT_EQ(overlap.total.self_intersecting_pairs, 1u);
  EXPECT_EQ(overlap.total.topology.non_manifold_edges, 0u);
  // Sharing one point, with the other triangle piercing through: intersecting.
  const InspectReport pierce = inspect_text("v 0 0 0\nv 2 0 0\nv 0 2 0\nv 0.5 0.5 -1\nv 0.5 0.5 1\nf 1 2 3\nf 1 4 5\n");
  EXPECT_EQ(pierce.total.self_intersecting_pairs, 1u);
}

TEST(Inspect, DegenerateDuplicateAndDuplicatedPositions) {
  const InspectReport r = inspect_text(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 0 0 0\n"
      "f 1 2 3\nf 3 2 1\nf 1 2 4\nf 5 2 3\n");  // duplicate (reversed), collinear, duplicate via the twin point
  EXPECT_EQ(r.total.degenerate_triangles, 1u);
  EXPECT_EQ(r.total.duplicate_faces, 1u);
  EXPECT_EQ(r.total.coincident_faces, 1u);
  EXPECT_EQ(r.total.duplicated_positions, 1u);
}

TEST(Inspect, UnreferencedPoints) {
  const InspectReport r = inspect_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 9 9 9\nv 8 8 8\nf 1 2 3\n");
  EXPECT_EQ(r.total.topology.unreferenced_points, 2u);
  EXPECT_EQ(r.total.points, 3u);
}

TEST(Inspect, UVSphereWithOneSeam) {
  const int segments = 12, rings = 8;
  const InspectReport r = inspect_text(uv_sphere(segments, rings));
  const auto& t = r.total.topology;
  EXPECT_EQ(r.total.points, std::size_t(2 + segments * (rings - 1)));
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_EQ(t.non_manifold_vertices, 0u);
  EXPECT_EQ(t.inconsistent_edges, 0u);
  ASSERT_TRUE(t.genus.has_value());
  EXPECT_EQ(*t.genus, 0);
  EXPECT_EQ(r.total.uv.islands, 1u);
  EXPECT_EQ(r.total.uv.seam_edges, std::size_t(rings));
  EXPECT_EQ(r.total.faces_without_uv, 0u);
  EXPECT_EQ(r.total.uv.flipped_uv_triangles, 0u);
  EXPECT_EQ(r.total.uv.zero_area_uv_triangles, 0u);
  EXPECT_EQ(r.total.self_intersecting_pairs, 0u);
}

TEST(Inspect, FlippedAndZeroAreaUVTriangles) {
  // Four triangles of one chart; the last has its UVs mirrored, one more has all UVs collinear.
  const InspectReport r = inspect_text(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 2 0\nvt 2 1\nvt 3 0.5\nvt 0.5 0.5\n"
      "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\nf 2/2 5/5 6/6\nf 2/2 6/6 3/3\n"
      "v 5 0 0\nv 6 0 0\nv 5 1 0\nf 7/1 8/5 9/2\n"
      "v 7 0 0\nv 8 0 0\nv 7 1 0\nf 10/1 11/4 12/2\n");
  EXPECT_EQ(r.total.uv.islands, 3u);
  EXPECT_EQ(r.total.uv.zero_area_uv_triangles, 1u);
  // The lone mirrored triangle is its own island, dominant orientation mirrored: counted as a mirrored island.
  EXPECT_EQ(r.total.uv.mirrored_islands, 1u);
}

TEST(Inspect, FlippedTriangleInsideAnIsland) {
  // A strip of three triangles where the middle one's UV corner is folded over: flipped in its island.
  const InspectReport r = inspect_text(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 0 0\n"
      "vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt 2 0\nvt 0.2 0.2\n"
      "f 1/1 2/2 3/3\nf 2/2 4/6 3/3\nf 2/2 5/5 4/6\n");
  EXPECT_EQ(r.total.uv.islands, 1u);
  EXPECT_EQ(r.total.uv.flipped_uv_triangles, 1u);
  EXPECT_EQ(r.total.uv.mirrored_islands, 0u);
}

TEST(Triangulate, NonConvexPolygonCoversItsAreaExactly) {
  // An L-shaped hexagon (area 3) and a comb (area 5) in a tilted plane: fans would leave the polygon.
  const std::vector<std::vector<simready::Vec2>> shapes = {
      {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}},
      {{0, 0}, {5, 0}, {5, 2}, {4, 2}, {4, 1}, {3, 1}, {3, 2}, {2, 2}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}};
  const std::vector<double> areas = {3.0, 8.0};
  const simready::Vec3 u = simready::Vec3(1, 0, 1).normalized(), v(0, 1, 0);
  const simready::Vec3 n = u.cross(v);
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    std::vector<simready::Vec3> corners;
    for (const auto& q : shapes[s]) corners.push_back(q.x() * u + q.y() * v);
    const auto tris = simready::triangulate_polygon(corners);
    ASSERT_EQ(tris.size(), corners.size() - 2);
    double area = 0;
    for (const auto& t : tris) {
      const simready::Vec3 c = (corners[t[1]] - corners[t[0]]).cross(corners[t[2]] - corners[t[0]]);
      EXPECT_GT(c.dot(n), 0) << "triangle not oriented like its polygon";
      area += 0.5 * c.norm();
      // The centroid must lie inside the polygon: no triangle outside the L or the comb's notches.
      const simready::Vec3 g = (corners[t[0]] + corners[t[1]] + corners[t[2]]) / 3.0;
      const double x = g.dot(u), y = g.dot(v);
      const bool in_notch = s == 0 ? (x > 1 && y > 1) : (y > 1 && ((x > 1 && x < 2) || (x > 3 && x < 4)));
      EXPECT_FALSE(in_notch) << "triangle outside the polygon, in a notch";
    }
    EXPECT_NEAR(area, areas[s], 1e-12);
  }
}

TEST(Triangulate, KeepsUVsPartsAndMaterials) {
  const Mesh m = io::read_obj_text("v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\n"
                                   "vt 0 0\nvt 1 0\nvt 1 .5\nvt .5 .5\nvt .5 1\nvt 0 1\n"
                                   "g L\nusemtl m\nf 1/1 2/2 3/3 4/4 5/5 6/6\n", "l.obj");
  std::vector<simready::Index> origin;
  const Mesh t = simready::triangulate(m, &origin);
  ASSERT_EQ(t.num_faces(), 4u);
  for (std::size_t f = 0; f < t.num_faces(); ++f) {
    EXPECT_EQ(origin[f], 0u);
    EXPECT_EQ(t.part_names[t.face_part[f]], "L");
    EXPECT_EQ(t.material_names[t.face_material[f]], "m");
    for (auto c = t.face_begin(f); c < t.face_end(f); ++c) EXPECT_EQ(t.corner_uv[c], t.corner_point[c]);
  }
}

TEST(Weld, MergesCoincidentPositionsAndKeepsSeams) {
  // Two triangles stored with split vertices along their shared edge, with different UVs there.
  Mesh m = io::read_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                             "vt 0 0\nvt 1 0\nvt 0 1\nvt .6 0\nvt 0 .6\nvt 1 1\n"
                             "f 1/1 2/2 3/3\nf 4/4 6/6 5/5\n", "w.obj");
  const InspectReport before = simready::inspect(m, "w.obj");
  EXPECT_EQ(before.total.topology.boundary_edges, 6u);
  EXPECT_EQ(before.total.duplicated_positions, 2u);
  EXPECT_EQ(before.total.welded_boundary_edges, 4u);
  EXPECT_EQ(simready::weld_points(m), 2u);
  EXPECT_EQ(m.points.size(), 4u);
  EXPECT_EQ(m.uvs.size(), 6u);
  EXPECT_EQ(m.corner_uv[3], 3u);
  const InspectReport after = simready::inspect(m, "w.obj");
  EXPECT_EQ(after.total.topology.boundary_edges, 4u);
  EXPECT_EQ(after.total.uv.seam_edges, 1u);
  EXPECT_EQ(after.total.uv.islands, 2u);
}

TEST(Weld, ToleranceMergesNearbyPointsOnly) {
  Mesh m = io::read_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1.0000001 0 0\nv 0 1 0.5\nv 1 1 0\nf 1 2 3\nf 4 6 5\n", "w.obj");
  EXPECT_EQ(simready::weld_points(m, 1e-6), 1u);
  EXPECT_EQ(m.points.size(), 5u);
}

TEST(InspectJson, HasEveryFigure) {
  const nlohmann::json j = simready::to_json(inspect_text(cube(1)));
  for (const char* key : {"points", "faces", "triangles", "components", "boundary_edges", "boundary_loops", "non_manifold_edges",
                          "non_manifold_vertices", "inconsistently_oriented_edges", "degenerate_triangles", "duplicate_faces",
                          "duplicated_positions", "self_intersecting_pairs", "intersecting_pairs_with_other_parts",
                          "euler_characteristic", "genus", "uv", "bbox", "average_edge_length", "welded"})
    EXPECT_TRUE(j["total"].contains(key)) << key;
  EXPECT_EQ(j["total"]["boundary_loops"], 1);
  EXPECT_EQ(j["parts"].size(), 1u);
}
