// Stage 1 building blocks: robust signed distance fields, CSG between parts, isosurfaces, TetGen.
#include "simready/error.hpp"
#include "simready/mesh/intersections.hpp"
#include "simready/mesh/orientation.hpp"
#include "simready/mesh/topology.hpp"
#include "simready/mesh/triangle_bvh.hpp"
#include "simready/sdf/level_set.hpp"
#include "simready/sdf/winding_number.hpp"
#include "simready/tet/tetgen_check.hpp"

#include "shapes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

using simready::Index;
using simready::Triangle;
using simready::Vec3;
using simready::sdf::TriangleSoup;

namespace {

const double kPi = std::acos(-1.0);

/// Icosphere by subdivision: closed, outward, well shaped.
TriangleSoup icosphere(const Vec3& center, double radius, int levels) {
  return simready::test::as<TriangleSoup>(simready::test::icosphere(levels, radius, center));
}

TriangleSoup merged(const TriangleSoup& a, const TriangleSoup& b) {
  TriangleSoup s = a;
  const Index offset = static_cast<Index>(s.points.size());
  s.points.insert(s.points.end(), b.points.begin(), b.points.end());
  for (Triangle t : b.triangles) {
    for (Index& p : t) p += offset;
    s.triangles.push_back(t);
  }
  return s;
}

double enclosed_volume(const TriangleSoup& s) {
  double v = 0;
  for (const Triangle& t : s.triangles) v += s.points[t[0]].dot(s.points[t[1]].cross(s.points[t[2]]));
  return v / 6.0;
}

void expect_closed_manifold(const TriangleSoup& s, std::size_t components) {
  const simready::TopologyStats t = simready::analyze_topology(s.triangles, s.points.size());
  EXPECT_GT(s.triangles.size(), 0u);
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.non_manifold_vertices, 0u);
  EXPECT_EQ(t.inconsistent_edges, 0u);
  EXPECT_EQ(t.components, components);
  EXPECT_GT(enclosed_volume(s), 0.0);
}

}  // namespace

TEST(LevelSet, ClosedSphereRoundTripsItsVolume) {
  const TriangleSoup sphere = icosphere(Vec3::Zero(), 1.0, 4);
  const auto ls = simready::sdf::voxelize(sphere, 2.0 / 64);
  const TriangleSoup iso = simready::sdf::extract_isosurface(ls);
  expect_closed_manifold(iso, 1);
  EXPECT_NEAR(enclosed_volume(iso), enclosed_volume(sphere), 0.01 * enclosed_volume(sphere));
  EXPECT_NEAR(ls.enclosed_volume(), enclosed_volume(sphere), 0.02 * enclosed_volume(sphere));
  EXPECT_TRUE(simready::intersecting_triangle_pairs(iso.points, iso.triangles).empty());
}

TEST(LevelSet, WindingNumberSignClosesHolesAndIgnoresFlippedFaces) {
  TriangleSoup broken = icosphere(Vec3::Zero(), 1.0, 4);
  const double full_volume = enclosed_volume(broken);
  // A hole: drop every triangle whose centroid is near the north pole; flip every 10th of the rest.
  std::vector<Triangle> kept;
  for (std::size_t i = 0; i < broken.triangles.size(); ++i) {
    Triangle t = broken.triangles[i];
    const Vec3 c = (broken.points[t[0]] + broken.points[t[1]] + broken.points[t[2]]) / 3.0;
    if (c.z() > 0.9) continue;
    if (i % 10 == 0) std::swap(t[1], t[2]);
    kept.push_back(t);
  }
  broken.triangles = kept;
  // The winding number counts orientation: flipped faces are repaired first, as the pipeline does.
  const simready::OrientationRepair repair = simready::orient_consistently(broken.points, broken.triangles);
  EXPECT_GT(repair.flipped_in_patches, 0u);
  const TriangleSoup iso = simready::sdf::extract_isosurface(simready::sdf::voxelize(broken, 2.0 / 64));
  expect_closed_manifold(iso, 1);
  // The hole is capped near where the sphere was: the volume stays within a few percent.
  EXPECT_NEAR(enclosed_volume(iso), full_volume, 0.03 * full_volume);
}

TEST(LevelSet, OverlappingAndNestedShellsOfOnePartBecomeOneSolid) {
  const TriangleSoup a = icosphere(Vec3(-0.4, 0, 0), 1.0, 3), b = icosphere(Vec3(0.4, 0, 0), 1.0, 3);
  const TriangleSoup inner = icosphere(Vec3(-0.4, 0, 0), 0.5, 3);
  const TriangleSoup iso = simready::sdf::extract_isosurface(simready::sdf::voxelize(merged(merged(a, b), inner), 0.04));
  expect_closed_manifold(iso, 1);  // the inner shell (winding number 2 inside) is not a surface
  EXPECT_TRUE(simready::intersecting_triangle_pairs(iso.points, iso.triangles).empty());
}

TEST(LevelSet, DifferenceWithClearanceLeavesAGap) {
  const TriangleSoup a = icosphere(Vec3(-0.5, 0, 0), 1.0, 4), b = icosphere(Vec3(0.5, 0, 0), 1.0, 4);
  const double voxel = 0.03, clearance = 0.05;
  auto la = simready::sdf::voxelize(a, voxel);
  const auto lb = simready::sdf::voxelize(b, voxel * 1.3);  // different voxels: b is resampled to a's
  simready::sdf::csg_difference(la, lb, clearance);
  const TriangleSoup iso_a = simready::sdf::extract_isosurface(la);
  const TriangleSoup iso_b = simready::sdf::extract_isosurface(lb);
  expect_closed_manifold(iso_a, 1);
  // Every point of the cut a keeps at least (almost) the clearance from b's surface.
  const simready::TriangleBVH tree_b(iso_b.points, iso_b.triangles);
  double closest = 1e9;
  for (const Vec3& p : iso_a.points) closest = std::min(closest, std::sqrt(tree_b.closest_point(p).squared_distance));
  EXPECT_GT(closest, 0.5 * clearance);
  EXPECT_LT(closest, clearance + 2 * voxel);
}

TEST(LevelSet, OneResamplingServesEveryPartOfTheSameVoxels) {
  // A large sphere and two small ones at finer voxels: one just inside its surface, one across it.
  const auto large = simready::sdf::voxelize(icosphere(Vec3::Zero(), 1.0, 4), 0.05);
  const double fine = 0.02;
  const TriangleSoup inside = icosphere(Vec3(0.7, 0, 0), 0.2, 3), across = icosphere(Vec3(0, 1.0, 0), 0.2, 3);
  auto a1 = simready::sdf::voxelize(inside, fine), a2 = simready::sdf::voxelize(across, fine);
  auto b1 = a1.copy(), b2 = a2.copy();
  // Each resampling the large one itself (csg_difference's own path) ...
  simready::sdf::csg_difference(a1, large, 0.0);
  simready::sdf::csg_difference(a2, large, 0.0);
  // ... or both using one resampling, made in the voxels of the first.
  const auto shared = simready::sdf::resampled(large, b1);
  EXPECT_DOUBLE_EQ(shared.voxel_size(), fine);
  simready::sdf::csg_difference(b1, shared, 0.0);
  simready::sdf::csg_difference(b2, shared, 0.0);
  EXPECT_TRUE(a1.empty());  // wholly inside the large sphere: nothing left
  EXPECT_TRUE(b1.empty());
  ASSERT_FALSE(a2.empty());
  EXPECT_EQ(b2.active_voxels(), a2.active_voxels());
  EXPECT_DOUBLE_EQ(b2.enclosed_volume(), a2.enclosed_volume());
  // Across the surface about half of the small sphere stays outside the large one.
  const double small = 4.0 / 3.0 * kPi * 0.2 * 0.2 * 0.2;
  EXPECT_GT(a2.enclosed_volume(), 0.3 * small);
  EXPECT_LT(a2.enclosed_volume(), 0.7 * small);
  // shared is left as it was for the next part.
  EXPECT_DOUBLE_EQ(shared.enclosed_volume(), simready::sdf::resampled(large, b1).enclosed_volume());
}

TEST(LevelSet, UnionAndIntersection) {
  const TriangleSoup a = icosphere(Vec3(-0.5, 0, 0), 1.0, 3), b = icosphere(Vec3(0.5, 0, 0), 1.0, 3);
  auto u = simready::sdf::voxelize(a, 0.04);
  auto i = u.copy();
  const auto lb = simready::sdf::voxelize(b, 0.04);
  simready::sdf::csg_union(u, lb);
  simready::sdf::csg_intersection(i, lb);
  // Two unit spheres 1 apart: lens volume = pi (4 + 1) (2 - 1)^2 / 12 ... = 5 pi / 12.
  const double sphere = 4.0 / 3.0 * kPi, lens = 5.0 * kPi / 12.0;
  EXPECT_NEAR(u.enclosed_volume(), 2 * sphere - lens, 0.03 * (2 * sphere - lens));
  EXPECT_NEAR(i.enclosed_volume(), lens, 0.05 * lens);
}

TEST(LevelSet, SmallGridAlignedCubeKeepsItsInside) {
  // A MakeHuman joint helper: a 0.0745 cube, 4.5 voxels wide. Its faces lie parallel to the grid,
  // so two neighbouring voxel centres across a face have distances that add up to exactly the
  // spacing: the sign of one must not spread to the other (it did, and the cube vanished).
  TriangleSoup cube;
  const double lo[3] = {-0.0372, 1.8294, 0.1113}, hi[3] = {0.0372, 1.9039, 0.1858};
  for (int k = 0; k < 8; ++k) cube.points.emplace_back(k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]);
  const Index quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    cube.triangles.push_back({q[0], q[1], q[2]});
    cube.triangles.push_back({q[0], q[2], q[3]});
  }
  ASSERT_GT(enclosed_volume(cube), 0.0);  // outward
  for (double voxel : {0.0165, 0.013, 0.01}) {
    SCOPED_TRACE(voxel);
    const TriangleSoup iso = simready::sdf::extract_isosurface(simready::sdf::voxelize(cube, voxel));
    ASSERT_FALSE(iso.triangles.empty());
    EXPECT_NEAR(enclosed_volume(iso), std::pow(0.0745, 3), 0.35 * std::pow(0.0745, 3));
    EXPECT_EQ(simready::analyze_topology(iso.triangles, iso.points.size()).boundary_edges, 0u);
  }
}

TEST(LevelSet, ThinSheetVanishes) {
  // An open square: it encloses nothing, so its winding number never passes 0.5.
  TriangleSoup sheet;
  sheet.points = {{0, 0, 0.0123}, {1, 0, 0.0123}, {1, 1, 0.0123}, {0, 1, 0.0123}};  // off the voxel centres
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  const auto ls = simready::sdf::voxelize(sheet, 0.02);
  EXPECT_TRUE(ls.empty());
  EXPECT_TRUE(simready::sdf::extract_isosurface(ls).triangles.empty());
}

TEST(LevelSet, MemoryEstimateGrowsWithResolution) {
  const double area = 4 * kPi;
  const double base = static_cast<double>(simready::sdf::estimate_voxelize_bytes(area, 1e6));  // fixed part only
  const double fine = simready::sdf::estimate_voxelize_bytes(area, 0.001) - base;
  const double coarse = simready::sdf::estimate_voxelize_bytes(area, 0.01) - base;
  EXPECT_NEAR(fine / coarse, 100.0, 1.0);  // voxel count grows with the square of the resolution
}

TEST(Tetgen, AcceptsAClosedSphereAndRefusesIntersectingShells) {
  const TriangleSoup sphere = icosphere(Vec3::Zero(), 1.0, 2);
  const auto ok = simready::tet::tetgen_accepts(sphere.points, sphere.triangles);
  EXPECT_TRUE(ok.accepted) << ok.message;
  EXPECT_GT(ok.tetrahedra, 0u);
  const TriangleSoup crossing = merged(sphere, icosphere(Vec3(0.5, 0, 0), 1.0, 2));
  const auto bad = simready::tet::tetgen_accepts(crossing.points, crossing.triangles);
  EXPECT_FALSE(bad.accepted);
  EXPECT_NE(bad.message.find("ntersect"), std::string::npos) << bad.message;
}

TEST(Orientation, RepairsFlippedFacesInvertedShellsAndKeepsCavities) {
  TriangleSoup outer = icosphere(Vec3::Zero(), 1.0, 3);
  TriangleSoup cavity = icosphere(Vec3::Zero(), 0.5, 2);
  for (Triangle& t : cavity.triangles) std::swap(t[1], t[2]);  // a cavity faces inwards
  TriangleSoup inverted = icosphere(Vec3(3, 0, 0), 0.5, 2);
  for (Triangle& t : inverted.triangles) std::swap(t[1], t[2]);  // an outer shell modelled inside out
  TriangleSoup all = merged(merged(outer, cavity), inverted);
  for (std::size_t i = 0; i < outer.triangles.size(); i += 7) std::swap(all.triangles[i][1], all.triangles[i][2]);
  const simready::OrientationRepair r = simready::orient_consistently(all.points, all.triangles);
  EXPECT_EQ(r.flipped_in_patches, (outer.triangles.size() + 6) / 7);
  EXPECT_EQ(r.inverted_components, 1u);
  EXPECT_EQ(r.cavities_kept, 1u);
  EXPECT_EQ(simready::analyze_topology(all.triangles, all.points.size()).inconsistent_edges, 0u);
  // Outer sphere minus cavity plus the turned-around sphere.
  const double expected = 4.0 / 3.0 * kPi * (1.0 - 0.125 + 0.125);
  EXPECT_NEAR(enclosed_volume(all), expected, 0.05 * expected);
}

TEST(LevelSet, EveryVoxelTakesTheSideOfItsWindingNumber) {
  // Two overlapping shells, a nested one (w = 2 inside) and an open hole: leaves away from the
  // hole's edges are signed by line crossings, the others by evaluations and the spread, and all
  // must agree with the winding number itself. (Flipped faces are repaired before voxelizing: the
  // winding number has a bubble around each, which the sign is right to ignore.)
  TriangleSoup holed = icosphere(Vec3(0.35, 0, 0), 1.0, 4);
  std::vector<Triangle> kept;
  for (std::size_t i = 0; i < holed.triangles.size(); ++i) {
    Triangle t = holed.triangles[i];
    const Vec3 c = (holed.points[t[0]] + holed.points[t[1]] + holed.points[t[2]]) / 3.0;
    if (c.z() > 0.85) continue;
    kept.push_back(t);
  }
  holed.triangles = kept;
  const TriangleSoup soup =
      merged(merged(holed, icosphere(Vec3(-0.35, 0.1, 0), 0.9, 4)), icosphere(Vec3(-0.35, 0.1, 0), 0.4, 3));
  simready::sdf::VoxelizeStats stats;
  const auto ls = simready::sdf::voxelize(soup, 0.03, 3.0, &stats);
  EXPECT_GT(stats.leaves_by_crossings, 50u);
  const simready::FastWindingNumber reference(soup.points, soup.triangles, 3.0);
  std::size_t checked = 0, wrong = 0;
  ls.for_each_active([&](const Vec3& p, double value) {
    const double w = reference(p);
    if (std::abs(w - 0.5) < 0.1) return;  // the approximation's error decides there
    ++checked;
    wrong += (value < 0) != (w > 0.5);
  });
  EXPECT_GT(checked, 100000u);
  EXPECT_EQ(wrong, 0u);
  EXPECT_LT(stats.winding_evaluations, checked / 10);
}
