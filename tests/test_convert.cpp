// Stage 1 end to end: `convert` on our example and on real models, and its command-line contract.
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/inspect.hpp"
#include "simready/pipeline/convert.hpp"
#include "shapes.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;
using simready::test::run_cli;
using simready::test::scratch_dir;

namespace {

const std::string kExample = std::string(SIMREADY_EXAMPLES_DIR) + "/capsules.obj";

/// Asserts every figure that makes a converted part simulation ready.
void expect_simulation_ready(const nlohmann::json& report) {
  ASSERT_TRUE(report.contains("parts"));
  EXPECT_EQ(report["total"]["intersecting_pairs_between_parts"], 0);
  EXPECT_TRUE(report["total"]["simulation_ready"].get<bool>());
  for (const auto& p : report["parts"]) {
    SCOPED_TRACE(p["name"].get<std::string>());
    const auto& v = p["verification"];
    EXPECT_EQ(v["boundary_edges"], 0);
    EXPECT_EQ(v["non_manifold_edges"], 0);
    EXPECT_EQ(v["non_manifold_vertices"], 0);
    EXPECT_EQ(v["inconsistently_oriented_edges"], 0);
    EXPECT_EQ(v["degenerate_triangles"], 0);
    EXPECT_EQ(v["self_intersecting_pairs"], 0);
    EXPECT_EQ(v["intersecting_pairs_with_other_parts"], 0);
    EXPECT_TRUE(v["oriented_outward"].get<bool>());
    EXPECT_TRUE(v["tetgen"]["accepted"].get<bool>()) << v["tetgen"]["message"];
  }
}

nlohmann::json convert_model(const std::string& path, simready::pipeline::ConvertOptions options = {}) {
  const simready::Mesh mesh = simready::io::read_mesh(path);
  const auto result = simready::pipeline::convert(mesh, options);
  for (const auto& f : result.failures) ADD_FAILURE() << f;
  return result.report;
}

/// Stage 1 alone (the UV cut remeshes again along the seams; test_uv.cpp measures that result).
simready::pipeline::ConvertOptions stage1_only() {
  simready::pipeline::ConvertOptions o;
  o.uv_transfer = "none";
  return o;
}

}  // namespace

TEST(Convert, ExampleCapsulesBecomeTwoDisjointClosedParts) {
  const fs::path dir = scratch_dir();
  const std::string out = (dir / "out.obj").string(), report = (dir / "report.json").string();
  const auto r = run_cli("convert '" + kExample + "' -o '" + out + "' --report '" + report + "' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(simready::test::read_text(report));
  expect_simulation_ready(j);
  ASSERT_EQ(j["parts"].size(), 2u);
  EXPECT_EQ(j["parts"][0]["name"], "capsule_a");
  // The output file holds both parts as groups, with the material, and inspects clean.
  const simready::Mesh m = simready::io::read_mesh(out);
  const simready::InspectReport ins = simready::inspect(m, out);
  EXPECT_EQ(ins.parts.size(), 2u);
  EXPECT_EQ(ins.total.topology.boundary_edges, 0u);
  EXPECT_EQ(ins.total.intersecting_pairs_with_other_parts, 0u);
  EXPECT_EQ(ins.total.self_intersecting_pairs, 0u);
  ASSERT_EQ(m.material_names.size(), 1u);
  EXPECT_EQ(m.material_names[0], "skin");
  // The source's library, referenced from the output's folder.
  ASSERT_EQ(m.material_libraries.size(), 1u);
  EXPECT_TRUE(fs::equivalent(fs::path(out).parent_path() / m.material_libraries[0],
                             fs::path(SIMREADY_EXAMPLES_DIR) / "capsules.mtl"));
  // The hole of capsule_b is closed: one component per part, genus 0.
  EXPECT_EQ(ins.parts[1].topology.components, 1u);
  EXPECT_EQ(ins.parts[1].topology.genus, 0);
}

TEST(Convert, MergeAllGivesOneSurface) {
  simready::pipeline::ConvertOptions o;
  o.merge = simready::pipeline::MergeMode::all;
  o.resolution = 96;
  const nlohmann::json j = convert_model(kExample, o);
  expect_simulation_ready(j);
  ASSERT_EQ(j["parts"].size(), 1u);
  EXPECT_EQ(j["parts"][0]["name"], "merged");
  EXPECT_EQ(j["parts"][0]["verification"]["components"], 1);
}

TEST(Convert, CsgDifferenceAndPriority) {
  simready::pipeline::ConvertOptions o;
  o.resolution = 96;
  o.priority = {"capsule_b", "capsule_a"};  // b keeps its shape, a is cut back
  const nlohmann::json j = convert_model(kExample, o);
  expect_simulation_ready(j);
  EXPECT_EQ(j["parts"][0]["name"], "capsule_b");
  const double va = j["parts"][1]["verification"]["enclosed_volume"], vb = j["parts"][0]["verification"]["enclosed_volume"];
  EXPECT_LT(va, vb);  // same capsules: the one cut back is smaller
}

TEST(ConvertCli, BadOptionsExitWith2AndWriteNothing) {
  const fs::path dir = scratch_dir();
  const std::string out = (dir / "out.obj").string();
  auto r = run_cli("convert '" + kExample + "' -o '" + (dir / "out.stl").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("output must be an .obj or .ply file"), std::string::npos) << r.err;
  r = run_cli("convert '" + kExample + "' -o '" + out + "' --resolution 64 --voxel-size 0.1");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = run_cli("convert '" + kExample + "' -o '" + out + "' --csg 'capsule_a-nothere'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no part named 'nothere'"), std::string::npos) << r.err;
  r = run_cli("convert '" + kExample + "' -o '" + out + "' --csg 'a/b'");
  EXPECT_EQ(r.exit_code, 2);
  r = run_cli("convert '" + kExample + "' -o '" + out + "' --resolution 4000 --max-memory 0.01");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--max-memory"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("capsule_a"), std::string::npos) << r.err;
  r = run_cli("convert '" + kExample + "' -o '" + out + "' --uv-tolerance -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--uv-tolerance"), std::string::npos) << r.err;
  r = run_cli("convert '" + kExample + "' -o '" + out + "' --uv-jump -2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--uv-jump"), std::string::npos) << r.err;
  r = run_cli("convert '" + kExample + "' -o '" + out + "' --uv-bend -4");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--uv-bend"), std::string::npos) << r.err;
  r = run_cli("convert '" + kExample + "' -o '" + out + "' --snap-ratio 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--snap-ratio"), std::string::npos) << r.err;
  r = run_cli("convert '" + (dir / "missing.obj").string() + "' -o '" + out + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(fs::is_empty(dir)) << "nothing may be left in the output folder";
}

// Real models, default settings (resolution 256, UV cut): every part must come out simulation
// ready, after the UV stage's cut and remesh along the seams too, and fill with tetrahedra
// (TetGen with quality refinement) whose volume is the surface's.
class ConvertRealModel : public ::testing::TestWithParam<const char*> {};

TEST_P(ConvertRealModel, EveryPartIsSimulationReadyAndTetrahedralizes) {
  SIMREADY_REQUIRE_MODEL(path, GetParam());
  simready::pipeline::ConvertOptions o;
  o.tetrahedralize = true;
  const nlohmann::json j = convert_model(path, o);
  expect_simulation_ready(j);
  ASSERT_TRUE(j["total"].contains("tetrahedralization"));
  const nlohmann::json& t = j["total"]["tetrahedralization"]["total"];
  EXPECT_EQ(t["parts"], j["parts"].size());
  EXPECT_GT(t["tetrahedra"].get<std::size_t>(), 0u);
  EXPECT_EQ(t["non_positive_tets"], 0);
  EXPECT_LT(t["volume_relative_difference"].get<double>(), 1e-6);
  for (const auto& p : j["parts"]) {
    SCOPED_TRACE(p["name"].get<std::string>());
    ASSERT_TRUE(p.contains("tetrahedralization"));
    EXPECT_TRUE(p["tetrahedralization"]["ok"].get<bool>());
    EXPECT_LT(p["tetrahedralization"]["quality"]["volume_relative_difference"].get<double>(), 1e-6);
    EXPECT_GT(p["tetrahedralization"]["quality"]["min_dihedral_degrees"].get<double>(), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Data, ConvertRealModel,
                         ::testing::Values("classic_uv/spot_triangulated.obj", "classic_uv/bob_tri.obj",
                                           "anatomical_nouv/cgal_femur.off", "anatomical_nouv/sofa_liver_coarse.obj",
                                           "anatomical_nouv/cgal_bones.off", "anatomical_uv/sofa_tongue.obj",
                                           "broken_nouv/cgal_elephant-with-holes.off",
                                           "broken_nouv/openscad_issue1580-back-to-back.stl",
                                           "broken_uv/sofa_frog_body.obj", "broken_nouv/manifold_self_intersectA.obj",
                                           "broken_nouv/manifold_openscad-nonmanifold-crash.obj"),
                         [](const auto& info) { return ::simready::test::test_name_from_path(info.param); });

// Issue 3's quality figures on the clean models at default settings (resolution 256).
class ConvertCleanModel : public ::testing::TestWithParam<const char*> {};

TEST_P(ConvertCleanModel, TrianglesAreWellShaped) {
  SIMREADY_REQUIRE_MODEL(path, GetParam());
  const nlohmann::json j = convert_model(path, stage1_only());
  for (const auto& p : j["parts"]) {
    EXPECT_GE(p["quality"]["fraction_angles_at_least_25_degrees"].get<double>(), 0.99);
    EXPECT_EQ(p["quality"]["angles_below_10_degrees"], 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Data, ConvertCleanModel,
                         ::testing::Values("classic_uv/spot_triangulated.obj", "classic_uv/bob_tri.obj",
                                           "anatomical_nouv/cgal_femur.off",
                                           "anatomical_uv/makehuman_body_only_EXTRACTED.obj"),
                         [](const auto& info) { return ::simready::test::test_name_from_path(info.param); });

TEST(ConvertCleanModel, SpotAndBobStayWithinATenthOfAnEdgeAndAThousandthOfTheDiagonal) {
  // The paper's RSD (distance / source edge length) and issue 3's 0.1% of the bounding box
  // diagonal on the two clean UV models: their horns, ears and handles curve more than the
  // isosurface's sizing sees, so this holds only with the refinement against the source.
  for (const char* name : {"classic_uv/spot_triangulated.obj", "classic_uv/bob_tri.obj"}) {
    SIMREADY_REQUIRE_MODEL(path, name);
    SCOPED_TRACE(path);
    const nlohmann::json j = convert_model(path, stage1_only());
    const auto& d = j["parts"][0]["distance_to_source"]["result_to_source"];
    EXPECT_LE(d["rsd_max"].get<double>(), 0.10);
    EXPECT_LE(d["max_fraction_of_bbox_diagonal"].get<double>(), 0.001);
    EXPECT_LT(d["fraction_beyond_threshold"].get<double>(), 0.001);  // no surface lost or invented
    EXPECT_GE(j["parts"][0]["remesh"]["refined_off_source"]["rounds_kept"].get<int>(), 1);
  }
}

// The 184k-triangle heart: its thin walls made the remesh of sub04 fold through itself (4 pairs),
// and the whole part fell back to the raw isosurface (869k triangles, angles down to 0.02
// degrees). Remeshing finer only around the folds must give every part a remeshed surface.
TEST(ConvertHeart, ThinWallsAreRemeshedFinerLocallyNotLeftAsTheIsosurface) {
  SIMREADY_REQUIRE_MODEL(path, "anatomical_nouv/chai3d_heart_CONVERTED_from3ds.obj");
  const nlohmann::json j = convert_model(path, stage1_only());
  expect_simulation_ready(j);
  std::size_t triangles = 0;
  for (const auto& p : j["parts"]) {
    SCOPED_TRACE(p["name"].get<std::string>());
    EXPECT_FALSE(p["remesh"].contains("fallback")) << p["remesh"].dump();
    EXPECT_GT(p["quality"]["min_angle_degrees"].get<double>(), 0.5);
    triangles += p["verification"]["triangles"].get<std::size_t>();
  }
  EXPECT_LT(triangles, 300000u);  // the source has 184k; the raw isosurface alone had 869k
}

namespace {

/// A body sphere (radius 1) and \p inner small spheres (radius 0.15) wholly inside it, each its
/// own part, after it in file order.
simready::Mesh body_with_inner_spheres(int inner) {
  simready::Mesh m;
  auto add = [&](const simready::test::Shape& s, const std::string& part) {
    const simready::Index base = static_cast<simready::Index>(m.points.size()), p = m.part_index(part);
    m.points.insert(m.points.end(), s.points.begin(), s.points.end());
    for (const simready::Triangle& t : s.triangles) {
      const simready::Index c[3] = {base + t[0], base + t[1], base + t[2]};
      m.add_face(c, nullptr, 3, p, simready::kNone);
    }
  };
  add(simready::test::icosphere(3), "body");
  for (int i = 0; i < inner; ++i)
    add(simready::test::icosphere(2, 0.15, simready::Vec3(-0.5 + 0.25 * i, 0.1 * i, 0.0)), "inner_" + std::to_string(i));
  return m;
}

}  // namespace

TEST(Convert, PartsInsideAnEarlierPartVanishWithOneWarningThatSaysWhy) {
  simready::pipeline::ConvertOptions o = stage1_only();
  o.resolution = 64;
  // One: its own warning, naming the part it lies in and how to keep it.
  {
    const auto result = simready::pipeline::convert(body_with_inner_spheres(1), o);
    ASSERT_TRUE(result.ok());
    ASSERT_EQ(result.report["parts"].size(), 1u);
    ASSERT_EQ(result.warnings.size(), 1u);
    EXPECT_NE(result.warnings[0].find("part 'inner_0' vanished: it lies inside the earlier part 'body'"), std::string::npos)
        << result.warnings[0];
    EXPECT_NE(result.warnings[0].find("--priority"), std::string::npos);
    EXPECT_EQ(result.warnings[0].find("thinner"), std::string::npos);  // not blamed on the voxels
    ASSERT_EQ(result.report["vanished_parts"].size(), 1u);
    EXPECT_EQ(result.report["vanished_parts"][0]["inside_of"], nlohmann::json::array({"body"}));
  }
  // Five: one warning for all of them, every one listed in the report.
  {
    const auto result = simready::pipeline::convert(body_with_inner_spheres(5), o);
    ASSERT_TRUE(result.ok());
    ASSERT_EQ(result.report["parts"].size(), 1u);
    ASSERT_EQ(result.warnings.size(), 1u);
    EXPECT_NE(result.warnings[0].find("5 parts vanished, each lying inside earlier parts: 'inner_0', 'inner_1'"),
              std::string::npos)
        << result.warnings[0];
    const auto& vanished = result.report["vanished_parts"];
    ASSERT_EQ(vanished.size(), 5u);
    for (const auto& v : vanished) {
      EXPECT_EQ(v["reason"], "inside earlier parts");
      EXPECT_EQ(v["inside_of"], nlohmann::json::array({"body"}));
    }
  }
  // Listed first, the small spheres keep their shape and the body loses them.
  {
    o.priority = {"inner_0"};
    const auto result = simready::pipeline::convert(body_with_inner_spheres(1), o);
    ASSERT_TRUE(result.ok());
    ASSERT_EQ(result.report["parts"].size(), 2u);
    EXPECT_FALSE(result.report.contains("vanished_parts"));
  }
}
