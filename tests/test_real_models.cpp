// inspect on the real models of ../shared/data. The expected counts are those of the data README
// (taken by position index after fan triangulation), re-derived here as documented per test.
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/inspect.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using simready::InspectReport;

namespace {

InspectReport inspect_model(const std::string& path) {
  return simready::inspect(simready::io::read_mesh(path), path);
}

}  // namespace

TEST(RealModels, EveryModelLoadsAndInspects) {
  const fs::path dir = simready::test::data_dir();
  if (!fs::exists(dir)) GTEST_SKIP() << "real models not found at " << dir << " (set SIMREADY_DATA_DIR)";
  int models = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    const std::string ext = simready::io::lowercase_extension(entry.path().string());
    if (ext != "obj" && ext != "off" && ext != "stl" && ext != "ply" && ext != "glb" && ext != "gltf") continue;
    SCOPED_TRACE(entry.path().string());
    simready::io::Warnings warnings;
    const simready::Mesh mesh = simready::io::read_mesh(entry.path().string(), &warnings);
    simready::validate_structure(mesh);
    const InspectReport r = simready::inspect(mesh, entry.path().string());
    EXPECT_GT(r.total.triangles, 0u);
    EXPECT_FALSE(r.total.bbox.empty());
    EXPECT_GT(r.total.average_edge_length, 0.0);
    ++models;
  }
  EXPECT_GE(models, 22);
}

TEST(RealModels, SpotIsClosedWith13ChartsAnd288SeamEdges) {
  SIMREADY_REQUIRE_MODEL(path, "classic_uv/spot_triangulated.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 5856u);
  EXPECT_EQ(r.total.topology.boundary_edges, 0u);
  EXPECT_EQ(r.total.topology.non_manifold_edges, 0u);
  EXPECT_EQ(r.total.topology.components, 1u);
  EXPECT_EQ(r.total.topology.genus, 0);
  EXPECT_EQ(r.total.self_intersecting_pairs, 0u);
  EXPECT_EQ(r.total.uv.islands, 13u);
  EXPECT_EQ(r.total.uv.seam_edges, 288u);
}

TEST(RealModels, SpotQuadrangulatedMatchesTheTriangulatedOne) {
  SIMREADY_REQUIRE_MODEL(path, "classic_uv/spot_quadrangulated.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 5856u);
  EXPECT_EQ(r.total.quads, r.total.faces);
  EXPECT_EQ(r.total.uv.islands, 13u);
  EXPECT_EQ(r.total.uv.seam_edges, 288u);
  EXPECT_EQ(r.total.topology.genus, 0);
}

TEST(RealModels, BobIsAGenusOneDuckWith3Charts) {
  SIMREADY_REQUIRE_MODEL(path, "classic_uv/bob_tri.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 10688u);
  EXPECT_EQ(r.total.topology.boundary_edges, 0u);
  EXPECT_EQ(r.total.topology.genus, 1);
  EXPECT_EQ(r.total.uv.islands, 3u);
  EXPECT_EQ(r.total.uv.seam_edges, 300u);
  ASSERT_EQ(r.total.materials.size(), 1u);
}

TEST(RealModels, SofaTongueHasOneMirroredChart) {
  SIMREADY_REQUIRE_MODEL(path, "anatomical_uv/sofa_tongue.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 5084u);
  EXPECT_EQ(r.total.topology.boundary_edges, 0u);
  EXPECT_EQ(r.total.uv.islands, 1u);
  EXPECT_EQ(r.total.uv.seam_edges, 70u);
  EXPECT_EQ(r.total.uv.mirrored_islands, 1u);
  EXPECT_EQ(r.total.uv.flipped_uv_triangles, 0u);
}

TEST(RealModels, SofaTeethEveryTriangleItsOwnChart) {
  SIMREADY_REQUIRE_MODEL(path, "anatomical_uv/sofa_teeth.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 25718u);
  EXPECT_EQ(r.parts.size(), 32u);
  EXPECT_EQ(r.total.topology.boundary_loops, 2u);
  EXPECT_EQ(r.total.uv.islands, r.total.triangles);
  EXPECT_EQ(r.total.intersecting_pairs_with_other_parts, 202u);  // touching teeth
}

TEST(RealModels, MakehumanBodyIsClosedGenusZeroWith9Charts) {
  SIMREADY_REQUIRE_MODEL(path, "anatomical_uv/makehuman_body_only_EXTRACTED.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 26756u);
  EXPECT_EQ(r.total.topology.boundary_edges, 0u);
  EXPECT_EQ(r.total.topology.genus, 0);
  EXPECT_EQ(r.total.uv.islands, 9u);
  EXPECT_EQ(r.total.uv.seam_edges, 1133u);
}

TEST(RealModels, MakehumanWithHelpersHasInterPenetratingParts) {
  SIMREADY_REQUIRE_MODEL(path, "anatomical_uv/makehuman_base_with_helpers.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 36972u);
  EXPECT_EQ(r.parts.size(), 139u);
  EXPECT_EQ(r.total.topology.components, 154u);
  EXPECT_EQ(r.total.topology.boundary_loops, 28u);
  // The README's 168 islands are UV-space islands: helper parts reuse atlas regions.
  EXPECT_EQ(r.total.uv.uv_space_islands, 168u);
  EXPECT_GT(r.total.uv.islands, r.total.uv.uv_space_islands);
  // README: ~2364 SI pairs, all of them between inter-penetrating parts.
  EXPECT_NEAR(static_cast<double>(r.total.intersecting_pairs_with_other_parts), 2364.0, 0.05 * 2364);
}

TEST(RealModels, ChaiHeartDefects) {
  SIMREADY_REQUIRE_MODEL(path, "anatomical_nouv/chai3d_heart_CONVERTED_from3ds.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 184240u);
  EXPECT_EQ(r.parts.size(), 3u);
  EXPECT_EQ(r.total.topology.components, 35u);
  EXPECT_EQ(r.total.duplicate_faces, 2651u);
  EXPECT_EQ(r.total.duplicated_positions, 29131u);
  // README: 5336 non-manifold edges and 81 holes, counted with a slightly different tool.
  EXPECT_NEAR(static_cast<double>(r.total.topology.non_manifold_edges), 5336.0, 10.0);
  EXPECT_NEAR(static_cast<double>(r.total.topology.boundary_loops), 81.0, 10.0);
  EXPECT_FALSE(r.total.topology.genus.has_value());
}

TEST(RealModels, SpiderDefects) {
  SIMREADY_REQUIRE_MODEL(path, "broken_uv/assimp_spider/spider.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 1368u);
  EXPECT_EQ(r.parts.size(), 19u);
  EXPECT_EQ(r.total.topology.components, 19u);
  EXPECT_EQ(r.total.topology.boundary_loops, 8u);
  EXPECT_EQ(r.total.topology.inconsistent_edges, 10u);
  EXPECT_EQ(r.total.degenerate_triangles, 56u);
  EXPECT_EQ(r.total.self_intersecting_pairs + r.total.intersecting_pairs_with_other_parts, 317u);
  EXPECT_EQ(r.total.materials.size(), 4u);
  EXPECT_GT(r.total.uv.corners_outside_unit_square, 0u);
}

TEST(RealModels, FrogHasHolesFlippedEdgesAndFacesWithoutUVs) {
  SIMREADY_REQUIRE_MODEL(path, "broken_uv/sofa_frog_body.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 4754u);
  EXPECT_EQ(r.total.topology.boundary_loops, 3u);
  EXPECT_EQ(r.total.topology.inconsistent_edges, 6u);
  EXPECT_EQ(r.total.faces_without_uv, 68u);
}

TEST(RealModels, SofaManDefects) {
  SIMREADY_REQUIRE_MODEL(path, "broken_uv/sofa_man.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 5548u);
  EXPECT_EQ(r.total.topology.components, 25u);
  EXPECT_EQ(r.total.topology.boundary_loops, 45u);
  EXPECT_EQ(r.total.duplicated_positions, 425u);
  EXPECT_EQ(r.total.materials.size(), 10u);
}

TEST(RealModels, CleanNegativeControls) {
  for (const char* name : {"anatomical_nouv/cgal_femur.off", "broken_uv/sofa_raptor_8kp.obj", "anatomical_nouv/sofa_liver_coarse.obj"}) {
    SIMREADY_REQUIRE_MODEL(path, name);
    SCOPED_TRACE(path);
    const InspectReport r = inspect_model(path);
    EXPECT_EQ(r.total.topology.boundary_edges, 0u);
    EXPECT_EQ(r.total.topology.non_manifold_edges, 0u);
    EXPECT_EQ(r.total.topology.non_manifold_vertices, 0u);
    EXPECT_EQ(r.total.topology.inconsistent_edges, 0u);
  }
}

TEST(RealModels, LiverHas42UnreferencedPoints) {
  SIMREADY_REQUIRE_MODEL(path, "anatomical_nouv/sofa_liver_coarse.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 274u);
  EXPECT_EQ(r.total.topology.unreferenced_points, 42u);
}

TEST(RealModels, BonesTouchAndPenetrate) {
  SIMREADY_REQUIRE_MODEL(path, "anatomical_nouv/cgal_bones.off");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 4204u);
  EXPECT_EQ(r.total.topology.components, 26u);
  EXPECT_EQ(r.total.self_intersecting_pairs, 366u);
}

TEST(RealModels, ManifoldSelfIntersectAHas338Pairs) {
  SIMREADY_REQUIRE_MODEL(path, "broken_nouv/manifold_self_intersectA.obj");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 17160u);
  EXPECT_EQ(r.total.topology.boundary_edges, 0u);
  EXPECT_EQ(r.total.self_intersecting_pairs, 338u);
}

TEST(RealModels, OpenscadBackToBackTetrahedra) {
  SIMREADY_REQUIRE_MODEL(path, "broken_nouv/openscad_issue1580-back-to-back.stl");
  const InspectReport r = inspect_model(path);
  EXPECT_EQ(r.total.triangles, 10u);
  EXPECT_EQ(r.total.topology.non_manifold_edges, 2u);
  EXPECT_EQ(r.total.duplicate_faces, 1u);
  EXPECT_EQ(r.total.degenerate_triangles, 2u);
}
