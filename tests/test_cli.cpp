// The command-line contract: exit codes, messages naming the file and the problem, outputs.
#include "test_support.hpp"

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;
using simready::test::run_cli;
using simready::test::scratch_dir;
using simready::test::write_text;

namespace {

/// Expects exit code 2, nothing on stdout, and one error line naming \p file and \p fragment.
void expect_bad_input(const std::string& args, const std::string& file, const std::string& fragment) {
  const auto r = run_cli(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\nstderr: " << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("simready: error: " + file), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "expected one message line:\n" << r.err;
}

const std::string kExample = std::string(SIMREADY_EXAMPLES_DIR) + "/capsules.obj";

}  // namespace

TEST(Cli, InspectsTheExampleModel) {
  const auto r = run_cli("inspect '" + kExample + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("boundary edges / loops (holes)     8 / 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("capsule_a"), std::string::npos);
  EXPECT_NE(r.out.find("capsule_b"), std::string::npos);
}

TEST(Cli, InspectJsonIsOneObjectWithTheFigures) {
  const auto r = run_cli("inspect --json '" + kExample + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["total"]["parts"], 2);
  EXPECT_EQ(j["total"]["boundary_loops"], 1);
  EXPECT_EQ(j["total"]["components"], 2);
  EXPECT_GT(j["total"]["intersecting_pairs_with_other_parts"].get<int>(), 0);  // the capsules inter-penetrate
  EXPECT_EQ(j["total"]["self_intersecting_pairs"], 0);
  EXPECT_EQ(j["total"]["uv"]["islands"], 2);
  EXPECT_EQ(j["parts"].size(), 2u);
  EXPECT_EQ(j["parts"][0]["name"], "capsule_a");
  EXPECT_EQ(j["parts"][0]["boundary_edges"], 0);
  EXPECT_EQ(j["parts"][1]["boundary_edges"], 8);
}

TEST(Cli, UsageErrorsExitWith2) {
  EXPECT_EQ(run_cli("").exit_code, 2);
  EXPECT_EQ(run_cli("inspect").exit_code, 2);
  EXPECT_EQ(run_cli("frobnicate x.obj").exit_code, 2);
  EXPECT_EQ(run_cli("inspect --no-such-flag x.obj").exit_code, 2);
  EXPECT_EQ(run_cli("--help").exit_code, 0);
  const auto v = run_cli("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.out.find("simready"), std::string::npos);
}

TEST(Cli, EveryMalformedInputClassExitsWith2AndNamesTheProblem) {
  const fs::path dir = scratch_dir();
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  auto obj = [&](const std::string& name, const std::string& text) { return write_text(dir / name, text); };

  const std::string unknown = obj("model.xyz", tri + "f 1 2 3\n");
  expect_bad_input("inspect '" + unknown + "'", unknown, "unknown file type '.xyz'");

  const std::string missing = (dir / "missing.obj").string();
  expect_bad_input("inspect '" + missing + "'", missing, "cannot open file");

  expect_bad_input("inspect '" + dir.string() + "/'", dir.string(), "is a directory");

  const std::string malformed = obj("malformed.obj", "v 0 0 0\nv 1 zero 0\n");
  expect_bad_input("inspect '" + malformed + "'", malformed + ":2:", "malformed coordinate 'zero'");

  const std::string range = obj("range.obj", tri + "f 1 2 7\n");
  expect_bad_input("inspect '" + range + "'", range + ":4:", "position index 7 is out of range");

  const std::string nan = obj("nan.obj", "v 0 0 0\nv 1 0 0\nv 0 NaN 0\nf 1 2 3\n");
  expect_bad_input("inspect '" + nan + "'", nan + ":3:", "NaN or infinite");

  const std::string empty = obj("empty.obj", "# nothing here\n");
  expect_bad_input("inspect '" + empty + "'", empty, "no faces");

  const std::string zero_bytes = obj("zero.obj", "");
  expect_bad_input("inspect '" + zero_bytes + "'", zero_bytes, "no faces");

  // Binary STL that claims 2 triangles but holds one.
  std::string stl(80, ' ');
  const std::uint32_t count = 2;
  stl.append(reinterpret_cast<const char*>(&count), 4);
  stl.append(50, '\0');
  const std::string truncated = write_text(dir / "truncated.stl", stl);
  expect_bad_input("inspect '" + truncated + "'", truncated, "truncated");

  // Binary PLY cut short in its vertex data.
  const std::string ply_header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string truncated_ply = write_text(dir / "truncated.ply", ply_header + std::string(20, '\0'));
  expect_bad_input("inspect '" + truncated_ply + "'", truncated_ply, "truncated");
}

TEST(Cli, JsonSurvivesPartNamesThatAreNotUtf8) {
  // Found by the fuzzer: a group name with a 0xFF byte made the JSON writer throw.
  const std::string path = write_text(scratch_dir() / "latin1.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\ng caf\xe9\xff\nf 1 2 3\n");
  const auto r = run_cli("inspect --json '" + path + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["parts"].size(), 1u);
}
