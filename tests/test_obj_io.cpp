#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"
#include "simready/io/write_mesh.hpp"
#include "test_support.hpp"

#include <random>
#include <sstream>

using simready::InputError;
using simready::kNone;
using simready::Mesh;
namespace io = simready::io;
namespace fs = std::filesystem;

namespace {

/// Expects read_obj_text to fail with \p line and a message containing \p fragment.
void expect_obj_error(const std::string& text, long line, const std::string& fragment) {
  try {
    io::read_obj_text(text, "bad.obj");
    FAIL() << "no error for:\n" << text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "bad.obj");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    if (line > 0) {
      EXPECT_NE(std::string(e.what()).find("bad.obj:" + std::to_string(line) + ":"), std::string::npos) << e.what();
    }
  }
}

}  // namespace

TEST(ObjReader, ReadsPositionsUVsGroupsObjectsAndMaterials) {
  const std::string text =
      "# comment\n"
      "mtllib skin.mtl\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
      "vn 0 0 1\n"
      "o body\n"
      "usemtl skin\n"
      "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
      "g left arm\n"
      "usemtl bone\n"
      "f 1//1 2//1 3//1\n"
      "f 1 3 4 # trailing comment\n";
  const Mesh m = io::read_obj_text(text, "t.obj");
  simready::validate_structure(m);
  ASSERT_EQ(m.points.size(), 4u);
  ASSERT_EQ(m.uvs.size(), 4u);
  ASSERT_EQ(m.num_faces(), 3u);
  EXPECT_EQ(m.face_size(0), 4u);
  EXPECT_EQ(m.num_triangles_after_triangulation(), 4u);
  EXPECT_TRUE(m.face_has_uv(0));
  EXPECT_FALSE(m.face_has_uv(1));
  EXPECT_EQ(m.corner_uv[2], 2u);
  ASSERT_EQ(m.part_names.size(), 2u);
  EXPECT_EQ(m.part_names[m.face_part[0]], "body");
  EXPECT_EQ(m.part_names[m.face_part[1]], "left arm");
  EXPECT_EQ(m.material_names[m.face_material[0]], "skin");
  EXPECT_EQ(m.material_names[m.face_material[2]], "bone");
  ASSERT_EQ(m.material_libraries.size(), 1u);
  EXPECT_EQ(m.material_libraries[0], "skin.mtl");
}

TEST(ObjReader, ResolvesNegativeIndicesAndLineContinuations) {
  const std::string text =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
      "f -3/-3 -2/-2 \\\n  -1/-1\n"
      "v 0 0 \\\n 5\n"
      "f 1 2 -1\n";
  const Mesh m = io::read_obj_text(text, "t.obj");
  ASSERT_EQ(m.num_faces(), 2u);
  EXPECT_EQ(m.corner_point[0], 0u);
  EXPECT_EQ(m.corner_point[2], 2u);
  EXPECT_EQ(m.corner_uv[1], 1u);
  EXPECT_EQ(m.points.size(), 4u);
  EXPECT_DOUBLE_EQ(m.points[3].z(), 5.0);
  EXPECT_EQ(m.corner_point[5], 3u);
}

TEST(ObjReader, HandlesCrlfAndNamesUngroupedFacesDefault) {
  const Mesh m = io::read_obj_text("v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n", "t.obj");
  ASSERT_EQ(m.num_faces(), 1u);
  EXPECT_EQ(m.part_names[0], "default");
  EXPECT_EQ(m.face_material[0], kNone);
}

TEST(ObjReader, WarnsAboutIgnoredStatements) {
  io::Warnings w;
  io::read_obj_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\nf 1 2 3\n", "t.obj", "", &w);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("ignored 2 'l' statements"), std::string::npos) << w[0];
}

TEST(ObjReader, RejectsMalformedInputNamingFileAndLine) {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  expect_obj_error("v 0 0 0\nv 1 x 0\n", 2, "malformed coordinate 'x'");
  expect_obj_error("v 0 0\n", 1, "vertex needs 3 coordinates");
  expect_obj_error(tri + "f 1 2 4\n", 4, "position index 4 is out of range");
  expect_obj_error(tri + "vt 0 0\nf 1/1 2/2 3/1\n", 5, "texture coordinate index 2 is out of range");
  expect_obj_error(tri + "f 1 2 -4\n", 4, "relative position index -4 is out of range");
  expect_obj_error(tri + "f 0 1 2\n", 4, "index 0 is invalid");
  expect_obj_error("v 0 nan 0\n", 1, "NaN or infinite");
  expect_obj_error("v inf 0 0\n", 1, "NaN or infinite");
  expect_obj_error("v 1e999 0 0\n", 1, "out of range");
  expect_obj_error(tri + "f 1 2\n", 4, "at least 3 vertices");
  expect_obj_error(tri + "vt 0 0\nf 1/1 2 3\n", 5, "mixes corners");
  expect_obj_error(tri + "f 1/a 2 3\n", 4, "malformed texture coordinate index 'a'");
  expect_obj_error(tri + "f 1/1/1/1 2 3\n", 4, "malformed face corner");
  expect_obj_error(tri, 0, "no faces");
  expect_obj_error("", 0, "no faces");
  const char with_nul[] = "v 0 0 0\nv 1 0\0 0\n";
  expect_obj_error(std::string(with_nul, sizeof with_nul - 1), 2, "NUL byte");
}

TEST(ObjReader, ReadingAMissingFileNamesIt) {
  try {
    io::read_mesh("/nonexistent/folder/model.obj");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/folder/model.obj: cannot open file"), std::string::npos) << e.what();
  }
}

TEST(ReadMesh, RejectsUnknownExtension) {
  try {
    io::read_mesh("model.fbx");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("model.fbx: unknown file type '.fbx'"), std::string::npos) << e.what();
  }
}

TEST(ObjWriter, RoundTripsExactlyWithPartsMaterialsAndSeams) {
  Mesh m;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> coord(-1e3, 1e3);
  for (int i = 0; i < 5; ++i) m.points.emplace_back(coord(rng), coord(rng), 1.0 / 3.0 + coord(rng) * 1e-9);
  m.uvs = {{0, 0}, {1, 0}, {0.1, 0.9}, {0.5, 0.5}, {0.25, 0.75}};
  m.material_libraries = {"body.mtl"};
  const simready::Index a = m.part_index("skin"), b = m.part_index("bone");
  const simready::Index mat = m.material_index("mat_skin");
  const simready::Index p0[] = {0, 1, 2}, t0[] = {0, 1, 2};
  const simready::Index p1[] = {0, 2, 3, 4}, t1[] = {3, 2, 4, 1};  // point 0 and 2 with other UVs: a seam
  const simready::Index p2[] = {1, 3, 4};
  m.add_face(p0, t0, 3, a, mat);
  m.add_face(p2, nullptr, 3, b, kNone);
  m.add_face(p1, t1, 4, a, mat);
  const fs::path dir = simready::test::scratch_dir();
  const std::string path = (dir / "out.obj").string();
  io::write_obj(m, path);
  const Mesh r = io::read_obj(path);
  ASSERT_EQ(r.points.size(), m.points.size());
  for (std::size_t i = 0; i < m.points.size(); ++i) EXPECT_EQ(r.points[i], m.points[i]) << "point " << i;  // bit-exact
  for (std::size_t i = 0; i < m.uvs.size(); ++i) EXPECT_EQ(r.uvs[i], m.uvs[i]);
  ASSERT_EQ(r.num_faces(), 3u);
  // The writer groups faces by part: both "skin" faces first, then "bone".
  EXPECT_EQ(r.part_names[r.face_part[0]], "skin");
  EXPECT_EQ(r.part_names[r.face_part[1]], "skin");
  EXPECT_EQ(r.part_names[r.face_part[2]], "bone");
  EXPECT_EQ(r.material_names[r.face_material[1]], "mat_skin");
  EXPECT_EQ(r.corner_uv[3], 3u);
  EXPECT_EQ(r.corner_uv[4], 2u);
  EXPECT_FALSE(r.face_has_uv(2));
  EXPECT_EQ(r.material_libraries, m.material_libraries);
}

TEST(AtomicWrite, LeavesNoFileWhenWritingFails) {
  const fs::path dir = simready::test::scratch_dir();
  const std::string path = (dir / "out.obj").string();
  EXPECT_THROW(io::write_atomically(path, [](std::ostream& out) {
                 out << "partial";
                 throw std::runtime_error("simulated failure");
               }),
               std::runtime_error);
  EXPECT_TRUE(fs::is_empty(dir)) << "temporary or partial file left behind";
  // An existing file is kept intact when the replacement fails.
  simready::test::write_text(path, "old");
  EXPECT_THROW(io::write_atomically(path, [](std::ostream&) { throw std::runtime_error("fail"); }), std::runtime_error);
  EXPECT_EQ(simready::test::read_text(path), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicWrite, MissingFolderIsAnInputError) {
  try {
    io::write_atomically("/nonexistent/dir/out.obj", [](std::ostream& out) { out << "x"; });
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/out.obj: cannot create output file"), std::string::npos) << e.what();
  }
}

TEST(ObjReader, IgnoresTrailingNulPaddingWithAWarning) {
  // SOFA's exporter ends its files with the C string terminator.
  const char text[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n\n\0";
  io::Warnings w;
  const Mesh m = io::read_obj_text(std::string(text, sizeof text - 1), "t.obj", "", &w);
  EXPECT_EQ(m.num_faces(), 1u);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("NUL"), std::string::npos);
}
