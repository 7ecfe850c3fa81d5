// `simready check` (any mesh through simready's own checks, as the peer comparison uses it) and
// `convert --uv-compare` (the three UV transfers measured on one surface).
#include "simready/io/read_mesh.hpp"
#include "simready/pipeline/check.hpp"
#include "simready/pipeline/convert.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using namespace simready;
using simready::test::read_text;
using simready::test::run_cli;
using simready::test::scratch_dir;

namespace {
const std::string kExample = std::string(SIMREADY_EXAMPLES_DIR) + "/capsules.obj";
nlohmann::json read_json(const fs::path& p) { return nlohmann::json::parse(read_text(p)); }
}  // namespace

TEST(Check, TheBrokenExampleFailsForItsRealDefects) {
  const Mesh source = io::read_mesh(kExample);
  const pipeline::CheckResult r = pipeline::check(source, &source, {});
  EXPECT_FALSE(r.simulation_ready);
  const nlohmann::json& parts = r.report["parts"];
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0]["verification"]["boundary_edges"], 0);
  EXPECT_EQ(parts[1]["verification"]["boundary_edges"], 8);  // the hole of four missing quads
  EXPECT_GT(r.report["total"]["intersecting_pairs_between_parts"].get<int>(), 0);  // the capsules inter-penetrate
  // Against itself: no distance, no UV error.
  EXPECT_LT(r.report["total"]["distance_to_source"]["result_to_source"]["max"].get<double>(), 1e-9);
  EXPECT_LT(r.report["total"]["uv_fidelity"]["transferred"]["texels"]["max"].get<double>(), 1e-6);
}

TEST(Check, AgreesWithConvertOnConvertsOwnOutputAndCompareShowsTheBaselines) {
  const fs::path dir = scratch_dir();
  const std::string out = (dir / "out.obj").string(), report = (dir / "convert.json").string();
  auto r = run_cli("convert '" + kExample + "' -o '" + out + "' --resolution 96 --uv-compare --report '" + report + "' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("same surface, nearest"), std::string::npos) << r.out;
  const nlohmann::json conv = read_json(report);
  const nlohmann::json& cut = conv["total"]["uv_fidelity"]["transferred"];
  const nlohmann::json& nearest = conv["total"]["uv_comparison"]["nearest"]["transferred"];
  const nlohmann::json& island = conv["total"]["uv_comparison"]["island"]["transferred"];
  // Proximity transfer smears the seam triangles; island labelling and the cut far less.
  EXPECT_GT(nearest["broken_faces_percent"].get<double>(), 0.5);
  EXPECT_LT(cut["broken_faces_percent"].get<double>(), 0.5 * nearest["broken_faces_percent"].get<double>());
  EXPECT_LT(island["texels"]["p99"].get<double>(), nearest["texels"]["p99"].get<double>());

  const std::string check = (dir / "check.json").string();
  r = run_cli("check '" + out + "' --source '" + kExample + "' --report '" + check + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("simulation ready"), std::string::npos) << r.out;
  const nlohmann::json chk = read_json(check);
  EXPECT_TRUE(chk["total"]["simulation_ready"].get<bool>());
  EXPECT_EQ(chk["total"]["intersecting_pairs_between_parts"], 0);
  // The same surface measured by the same metric: nearly the same figures (check tells created
  // surface by a distance in voxels of the default resolution, convert by its own voxels).
  const nlohmann::json& again = chk["total"]["uv_fidelity"]["transferred"];
  const auto all_faces = [](const nlohmann::json& fid) {
    return fid["transferred"]["faces"].get<int>() + fid["created_surface"]["faces"].get<int>();
  };
  EXPECT_EQ(all_faces(chk["total"]["uv_fidelity"]), all_faces(conv["total"]["uv_fidelity"]));
  EXPECT_NEAR(again["broken_faces_percent"].get<double>(), cut["broken_faces_percent"].get<double>(), 0.05);
  EXPECT_NEAR(again["texels"]["p99"].get<double>(), cut["texels"]["p99"].get<double>(), 0.05);
  EXPECT_EQ(chk["total"]["uv_fidelity"]["created_surface"]["faces"].get<int>() > 0,
            conv["total"]["uv_fidelity"]["created_surface"]["faces"].get<int>() > 0);
  EXPECT_LT(chk["total"]["distance_to_source"]["result_to_source"]["max_fraction_of_bbox_diagonal"].get<double>(), 0.01);

  // Denser sampling, the same surface: 4 fixed and 32 area-uniform samples a face on average
  // against 4 and 4; the face figures hold (the largest error a maximum over more samples).
  const std::string dense = (dir / "dense.json").string();
  r = run_cli("check '" + out + "' --source '" + kExample + "' --uv-samples 32 --no-tetgen --report '" + dense + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json dense_report = read_json(dense);
  const nlohmann::json& more = dense_report["total"]["uv_fidelity"];
  EXPECT_EQ(more["random_samples_per_face"].get<double>(), 32);
  EXPECT_EQ(chk["total"]["uv_fidelity"]["random_samples_per_face"].get<double>(), 4);
  ASSERT_EQ(more["transferred"]["faces"], again["faces"]);
  const double fixed = 4 * again["faces"].get<double>();
  const double ratio = (more["transferred"]["samples"].get<double>() - fixed) / (again["samples"].get<double>() - fixed);
  EXPECT_NEAR(ratio, 8, 0.3);  // the area-uniform ones
  EXPECT_NEAR(more["transferred"]["texels"]["p99"].get<double>(), again["texels"]["p99"].get<double>(), 0.1);
  EXPECT_EQ(conv["options"]["uv_samples"].get<double>(), 4);
  r = run_cli("check '" + out + "' --source '" + kExample + "' --uv-samples -1");
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

TEST(Check, BadInputIsExitTwoNamingTheFile) {
  const fs::path dir = scratch_dir();
  const auto r = run_cli("check '" + (dir / "missing.obj").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing.obj"), std::string::npos) << r.err;
  const std::string empty = simready::test::write_text(dir / "empty.obj", "# nothing\n");
  EXPECT_EQ(run_cli("check '" + empty + "'").exit_code, 2);
}
