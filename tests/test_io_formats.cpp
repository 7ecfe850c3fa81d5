// PLY, STL, OFF and glTF readers and the PLY writer, on small files written here byte by byte
// (so every count, coordinate and UV is known), every error class, and the real models.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"
#include "simready/io/write_mesh.hpp"
#include "test_support.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <vector>

using simready::InputError;
using simready::Index;
using simready::kNone;
using simready::Mesh;
using simready::Vec2;
using simready::Vec3;
using simready::test::scratch_dir;
using simready::test::write_text;
namespace io = simready::io;
namespace fs = std::filesystem;

namespace {

/// Builds binary files value by value in a chosen byte order.
class Bytes {
 public:
  explicit Bytes(bool big_endian = false) : big_endian_(big_endian) {}
  Bytes& text(const std::string& s) {
    data_ += s;
    return *this;
  }
  template <class T>
  Bytes& put(T value) {
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    const std::uint16_t probe = 1;
    const bool host_little = *reinterpret_cast<const unsigned char*>(&probe) == 1;
    if (big_endian_ == host_little) std::reverse(raw, raw + sizeof(T));
    data_.append(reinterpret_cast<const char*>(raw), sizeof(T));
    return *this;
  }
  Bytes& zeros(std::size_t n) {
    data_.append(n, '\0');
    return *this;
  }
  const std::string& str() const { return data_; }
  std::size_t size() const { return data_.size(); }

 private:
  bool big_endian_;
  std::string data_;
};

/// Expects \p read to throw InputError whose message names \p path and contains every fragment.
void expect_input_error(const std::function<void()>& read, const std::string& path,
                        std::initializer_list<std::string> fragments) {
  try {
    read();
    ADD_FAILURE() << "no InputError for " << path;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << "path missing from: " << what;
    for (const std::string& f : fragments) EXPECT_NE(what.find(f), std::string::npos) << "'" << f << "' missing from: " << what;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got: " << e.what();
  }
}

/// The "path:line:" prefix InputError puts before a problem tied to a line.
std::string at_line(const std::string& path, long line) { return path + ":" + std::to_string(line) + ":"; }

Vec3 corner_position(const Mesh& m, Index corner) { return m.points[m.corner_point[corner]]; }
Vec2 corner_uv(const Mesh& m, Index corner) { return m.uvs[m.corner_uv[corner]]; }

// ----------------------------------------------------------------------------------------- PLY

const char* kAsciiPlyHeader =
    "ply\n"
    "format ascii 1.0\n"
    "comment hand-written test file\n"
    "element vertex 4\n"
    "property float x\n"
    "property float y\n"
    "property float z\n"
    "property float nx\n"
    "property uchar red\n"
    "property float u\n"
    "property float v\n"
    "element edge 1\n"
    "property int vertex1\n"
    "property int vertex2\n"
    "element face 2\n"
    "property list uchar int vertex_indices\n"
    "property int flags\n"
    "end_header\n";  // line 18; the body starts on line 19

const char* kAsciiPlyBody =
    "0 0 0 0 255 0 0\n"
    "1 0 0 0 255 1 0\n"
    "1 1 0 0 255 1 1\n"
    "0 1 0.5 0 255 0 1\n"
    "0 2\n"
    "3 0 1 2 7\n"
    "3 0 2 3 7\n";

TEST(PlyReader, AsciiPerVertexUvSkipsUnknownElementsAndProperties) {
  const auto dir = scratch_dir();
  const std::string path = write_text(dir / "quad.ply", std::string(kAsciiPlyHeader) + kAsciiPlyBody);
  const Mesh m = io::read_ply(path);
  simready::validate_structure(m);
  ASSERT_EQ(m.points.size(), 4u);
  ASSERT_EQ(m.num_faces(), 2u);
  EXPECT_EQ(m.points[3], Vec3(0, 1, 0.5));
  EXPECT_EQ(m.points[1], Vec3(1, 0, 0));
  ASSERT_EQ(m.uvs.size(), 4u);
  EXPECT_EQ(m.uvs[2], Vec2(1, 1));
  EXPECT_EQ(m.corner_uv, m.corner_point);  // per-vertex UVs: UV index = point index
  EXPECT_EQ(m.corner_point, (std::vector<Index>{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(m.part_names, std::vector<std::string>{"quad"});
  EXPECT_EQ(m.face_material[0], kNone);
}

TEST(PlyReader, AcceptsEveryUvSpelling) {
  const auto dir = scratch_dir();
  const std::pair<std::string, std::string> spellings[] = {
      {"s", "t"}, {"texture_u", "texture_v"}, {"texture_s", "texture_t"}};
  for (const auto& [u, v] : spellings) {
    const std::string text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
                             "property double z\nproperty float " + u + "\nproperty float " + v +
                             "\nelement face 1\nproperty list uchar uint vertex_index\nend_header\n"
                             "0 0 0 0 0\n1 0 0 0.25 0.75\n0 1 0 0 1\n3 0 1 2\n";
    const Mesh m = io::read_ply(write_text(dir / ("uv_" + u + ".ply"), text));
    ASSERT_EQ(m.uvs.size(), 3u) << u;
    EXPECT_EQ(m.uvs[1], Vec2(0.25, 0.75)) << u;
    EXPECT_EQ(m.corner_uv, m.corner_point) << u;
  }
}

TEST(PlyReader, PerFaceTexcoordKeepsSeam) {
  const auto dir = scratch_dir();
  // Two triangles share the edge 0-2; at point 0 they use different UVs (a seam), at point 2 the same.
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar int vertex_indices\nproperty list uchar float texcoord\nend_header\n"
      "0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
      "3 0 1 2 6 0 0 0.5 0 0.5 0.5\n"
      "3 0 2 3 6 0.75 0 0.5 0.5 0.75 0.5\n";
  const Mesh m = io::read_ply(write_text(dir / "seam.ply", text));
  simready::validate_structure(m);
  ASSERT_EQ(m.num_faces(), 2u);
  ASSERT_EQ(m.corner_point[0], m.corner_point[3]);  // same point...
  EXPECT_EQ(corner_uv(m, 0), Vec2(0, 0));           // ...two UVs
  EXPECT_EQ(corner_uv(m, 3), Vec2(0.75, 0));
  EXPECT_NE(m.corner_uv[0], m.corner_uv[3]);
  EXPECT_EQ(m.corner_uv[2], m.corner_uv[4]);  // equal UVs share one index, like OBJ vt
  EXPECT_EQ(m.uvs.size(), 5u);
}

/// The same three-vertex, one-face binary PLY in either byte order, with every scalar type as an
/// unknown property, an unknown list property and an unknown element with a list before the faces.
std::string binary_ply(bool big_endian, const std::string& index_name, float nan_x = 0.0f) {
  Bytes b(big_endian);
  b.text(std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") + " 1.0\n");
  b.text("element vertex 3\n");
  b.text("property char a\nproperty uchar b\nproperty short c\nproperty ushort d\nproperty int e\nproperty uint f\n");
  b.text("property float x\nproperty double y\n");
  b.text("property int8 g\nproperty uint8 h\nproperty int16 i\nproperty uint16 j\nproperty int32 k\nproperty uint32 l\n");
  b.text("property float32 z\nproperty float64 m\nproperty list uint16 int8 extra\n");
  b.text("element material 1\nproperty list int32 float32 diffuse\nproperty uchar shininess\n");
  b.text("element face 1\nproperty list uint8 uint32 " + index_name + "\nproperty list uchar float texcoord\n");
  b.text("property ushort tag\nend_header\n");
  const double xs[3] = {nan_x, 1.5, 0}, ys[3] = {0, 0, 2.25}, zs[3] = {-1, -1, -1};
  for (int i = 0; i < 3; ++i) {
    b.put<std::int8_t>(-5).put<std::uint8_t>(250).put<std::int16_t>(-300).put<std::uint16_t>(60000);
    b.put<std::int32_t>(-70000).put<std::uint32_t>(4000000000u);
    b.put<float>(static_cast<float>(xs[i])).put<double>(ys[i]);
    b.put<std::int8_t>(1).put<std::uint8_t>(2).put<std::int16_t>(3).put<std::uint16_t>(4);
    b.put<std::int32_t>(5).put<std::uint32_t>(6);
    b.put<float>(static_cast<float>(zs[i])).put<double>(7.0);
    b.put<std::uint16_t>(2).put<std::int8_t>(8).put<std::int8_t>(9);  // extra: 2 values
  }
  b.put<std::int32_t>(3).put<float>(0.1f).put<float>(0.2f).put<float>(0.3f).put<std::uint8_t>(10);  // material
  b.put<std::uint8_t>(3).put<std::uint32_t>(0).put<std::uint32_t>(1).put<std::uint32_t>(2);
  b.put<std::uint8_t>(6).put<float>(0.f).put<float>(0.f).put<float>(1.f).put<float>(0.f).put<float>(0.f).put<float>(0.5f);
  b.put<std::uint16_t>(99);
  return b.str();
}

void expect_binary_ply_content(const Mesh& m) {
  simready::validate_structure(m);
  ASSERT_EQ(m.points.size(), 3u);
  ASSERT_EQ(m.num_faces(), 1u);
  EXPECT_EQ(m.points[0], Vec3(0, 0, -1));
  EXPECT_EQ(m.points[1], Vec3(1.5, 0, -1));
  EXPECT_EQ(m.points[2], Vec3(0, 2.25, -1));
  EXPECT_EQ(m.corner_point, (std::vector<Index>{0, 1, 2}));
  ASSERT_TRUE(m.face_has_uv(0));
  EXPECT_EQ(corner_uv(m, 1), Vec2(1, 0));
  EXPECT_EQ(corner_uv(m, 2), Vec2(0, 0.5));
}

TEST(PlyReader, BinaryLittleEndianEveryScalarType) {
  const auto dir = scratch_dir();
  const std::string path = write_text(dir / "le.ply", binary_ply(false, "vertex_indices"));
  expect_binary_ply_content(io::read_ply(path));
}

TEST(PlyReader, BinaryBigEndianEveryScalarType) {
  const auto dir = scratch_dir();
  const std::string path = write_text(dir / "be.ply", binary_ply(true, "vertex_index"));
  expect_binary_ply_content(io::read_ply(path));
}

TEST(PlyReader, HeaderErrors) {
  const auto dir = scratch_dir();
  const std::string tail = "element vertex 0\nelement face 0\nend_header\n";
  struct Case {
    std::string name, text;
    long line;
    std::string fragment;
  };
  const Case cases[] = {
      {"magic", "plx\nformat ascii 1.0\n" + tail, 1, "'ply'"},
      {"format", "ply\nformat binary_middle_endian 1.0\n" + tail, 2, "unknown PLY format"},
      {"version", "ply\nformat ascii 2.0\n" + tail, 2, "unsupported PLY version"},
      {"early_property", "ply\nformat ascii 1.0\nproperty float x\n" + tail, 3, "before any element"},
      {"type", "ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\n" + tail, 4, "unknown PLY type 'flot'"},
      {"count", "ply\nformat ascii 1.0\nelement vertex many\n" + tail, 3, "malformed PLY element line"},
      {"keyword", "ply\nformat ascii 1.0\nvertices 3\n" + tail, 3, "unknown PLY header keyword"},
      {"float_list_count", "ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\n" + tail, 4,
       "count type must be an integer"},
      {"no_end", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", 4, "no end_header"},
      {"no_format", "ply\n" + tail, 4, "no format line"},
      {"no_xyz", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                 "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0\n3 0 0 0\n",
       3, "no 'z' property"},
  };
  for (const Case& c : cases) {
    const std::string path = write_text(dir / (c.name + ".ply"), c.text);
    SCOPED_TRACE(c.name);
    expect_input_error([&] { io::read_ply(path); }, path, {at_line(path, c.line), c.fragment});
  }
}

TEST(PlyReader, AsciiBodyErrorsNameTheLine) {
  const auto dir = scratch_dir();
  const std::string header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  // The body starts on line 10.
  struct Case {
    std::string name, body;
    long line;
    std::string fragment;
  };
  const Case cases[] = {
      {"bad_number", "0 0 0\n1 abc 0\n0 1 0\n3 0 1 2\n", 11, "malformed number 'abc'"},
      {"nan", "0 0 0\n1 0 0\n0 nan 0\n3 0 1 2\n", 12, "NaN or infinite"},
      {"inf", "0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n", 11, "NaN or infinite"},
      {"index", "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", 13, "index 7 out of range (3 vertices)"},
      {"negative_index", "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", 13, "out of range"},
      {"small_face", "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", 13, "face has 2 vertices"},
      {"too_few_values", "0 0 0\n1 0\n0 1 0\n3 0 1 2\n", 11, "too few values"},
      {"too_many_values", "0 0 0 9\n1 0 0\n0 1 0\n3 0 1 2\n", 10, "more values"},
      {"truncated", "0 0 0\n1 0 0\n", 11, "file ends after 2 of 3 'vertex' elements"},
      {"float_index", "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n", 13, "not a valid value for an integer"},
      {"long_list", "0 0 0\n1 0 0\n0 1 0\n200 0 1 2\n", 13, "declares 200 values"},
  };
  for (const Case& c : cases) {
    const std::string path = write_text(dir / (c.name + ".ply"), header + c.body);
    SCOPED_TRACE(c.name);
    expect_input_error([&] { io::read_ply(path); }, path, {at_line(path, c.line), c.fragment});
  }
}

TEST(PlyReader, NoFaces) {
  const auto dir = scratch_dir();
  const std::string vertices = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                               "property float z\n";
  const std::string no_element = write_text(dir / "points.ply", vertices + "end_header\n0 0 0\n");
  expect_input_error([&] { io::read_ply(no_element); }, no_element, {"no faces"});
  const std::string zero = write_text(
      dir / "zero.ply", vertices + "element face 0\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n");
  expect_input_error([&] { io::read_ply(zero); }, zero, {"no faces"});
}

TEST(PlyReader, TruncatedBinaryData) {
  const auto dir = scratch_dir();
  const std::string header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                             "property float y\nproperty float z\nelement face 1\n"
                             "property list uchar int vertex_indices\nend_header\n";
  // Vertices need 36 bytes; give 20.
  Bytes short_vertices;
  short_vertices.text(header).zeros(20);
  const std::string path = write_text(dir / "short_vertices.ply", short_vertices.str());
  expect_input_error([&] { io::read_ply(path); }, path,
                     {"truncated binary data", "expected 36 bytes", "'vertex'",
                      "file ends at byte " + std::to_string(short_vertices.size())});

  // Vertices complete, the face list declares 3 indices but only 1 follows.
  Bytes short_face;
  short_face.text(header).zeros(36).put<std::uint8_t>(3).put<std::int32_t>(0);
  const std::string face_path = write_text(dir / "short_face.ply", short_face.str());
  expect_input_error([&] { io::read_ply(face_path); }, face_path,
                     {"truncated binary data", "'face'", "file ends at byte " + std::to_string(short_face.size())});
}

TEST(PlyReader, HostileCountsFailWithoutHugeAllocations) {
  const auto dir = scratch_dir();
  // 4 billion vertices promised, a few bytes present: must be rejected before anything is reserved.
  Bytes huge;
  huge.text("ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty double x\nproperty double y\n"
            "property double z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n")
      .zeros(48);
  const std::string path = write_text(dir / "huge.ply", huge.str());
  expect_input_error([&] { io::read_ply(path); }, path, {"truncated binary data", "file ends at byte"});

  // A face list claiming 2^32-1 indices.
  Bytes huge_list;
  huge_list.text("ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                 "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n")
      .zeros(36)
      .put<std::uint32_t>(0xFFFFFFFFu)
      .zeros(12);
  const std::string list_path = write_text(dir / "huge_list.ply", huge_list.str());
  expect_input_error([&] { io::read_ply(list_path); }, list_path, {"truncated binary data", "vertex_indices"});

  // Ascii with an absurd count: the body simply runs out.
  const std::string ascii = write_text(
      dir / "huge_ascii.ply",
      "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n");
  expect_input_error([&] { io::read_ply(ascii); }, ascii, {"file ends after 1 of 4000000000"});
  // More vertices than 32-bit indices can address is refused from the header alone.
  const std::string wide = write_text(
      dir / "wide.ply",
      "ply\nformat ascii 1.0\nelement vertex 18446744073709551615\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n");
  expect_input_error([&] { io::read_ply(wide); }, wide, {"too many vertices"});
}

TEST(PlyReader, BinaryNanCoordinate) {
  const auto dir = scratch_dir();
  const std::string path =
      write_text(dir / "nan.ply", binary_ply(false, "vertex_indices", std::numeric_limits<float>::quiet_NaN()));
  expect_input_error([&] { io::read_ply(path); }, path, {"'vertex' #0", "NaN or infinite"});
}

TEST(PlyReader, BinaryIndexOutOfRange) {
  const auto dir = scratch_dir();
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
         "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n")
      .zeros(36);
  b.put<std::uint8_t>(3).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(2);
  b.put<std::uint8_t>(3).put<std::int32_t>(0).put<std::int32_t>(3).put<std::int32_t>(2);
  const std::string path = write_text(dir / "index.ply", b.str());
  expect_input_error([&] { io::read_ply(path); }, path, {"'face' #1", "index 3 out of range"});
}

Mesh seam_mesh_with_a_face_without_uv() {
  Mesh m;
  m.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), Vec3(0.1, 0.2, 1.0 / 3.0)};
  m.uvs = {Vec2(0, 0), Vec2(0.5, 0), Vec2(0.5, 0.5), Vec2(0.75, 0), Vec2(0.75, 0.5)};
  const Index part = m.part_index("p");
  const Index f0[3] = {0, 1, 2}, uv0[3] = {0, 1, 2};
  const Index f1[3] = {0, 2, 3}, uv1[3] = {3, 2, 4};  // point 0 again, with UV 3: a seam
  const Index f2[4] = {1, 4, 2, 3};                   // a quad without UVs
  m.add_face(f0, uv0, 3, part, kNone);
  m.add_face(f1, uv1, 3, part, kNone);
  m.add_face(f2, nullptr, 4, part, kNone);
  return m;
}

TEST(PlyWriter, RoundTripKeepsSeamsAndFacesWithoutUv) {
  const auto dir = scratch_dir();
  const Mesh original = seam_mesh_with_a_face_without_uv();
  const std::string path = (dir / "round.ply").string();
  io::write_ply(original, path);
  const std::string bytes = simready::test::read_text(path);
  EXPECT_EQ(bytes.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(bytes.find("property list uchar float texcoord\n"), std::string::npos);

  const Mesh back = io::read_ply(path);
  simready::validate_structure(back);
  EXPECT_EQ(back.points, original.points);  // doubles: exact, including 1/3
  EXPECT_EQ(back.corner_point, original.corner_point);
  EXPECT_EQ(back.face_start, original.face_start);
  ASSERT_TRUE(back.face_has_uv(0));
  ASSERT_TRUE(back.face_has_uv(1));
  EXPECT_FALSE(back.face_has_uv(2));
  for (Index c = 0; c < 6; ++c) EXPECT_EQ(corner_uv(back, c), corner_uv(original, c)) << "corner " << c;
  // The seam: corners 0 and 3 are on point 0 with different UVs.
  EXPECT_EQ(back.corner_point[0], back.corner_point[3]);
  EXPECT_NE(corner_uv(back, 0), corner_uv(back, 3));
  EXPECT_EQ(back.part_names, std::vector<std::string>{"round"});
}

TEST(PlyWriter, MeshWithoutUvWritesNoTexcoord) {
  const auto dir = scratch_dir();
  Mesh m;
  m.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  const Index f[3] = {0, 1, 2};
  m.add_face(f, nullptr, 3, m.part_index("p"), kNone);
  const std::string path = (dir / "plain.ply").string();
  io::write_ply(m, path);
  EXPECT_EQ(simready::test::read_text(path).find("texcoord"), std::string::npos);
  const Mesh back = io::read_ply(path);
  EXPECT_EQ(back.points, m.points);
  EXPECT_EQ(back.corner_uv, (std::vector<Index>{kNone, kNone, kNone}));
  EXPECT_TRUE(back.uvs.empty());
}

// ----------------------------------------------------------------------------------------- STL

const char* kAsciiStl =
    "solid wedge\n"
    "  facet normal 0 0 1\n"
    "    outer loop\n"
    "      vertex 0 0 0\n"
    "      vertex 1 0 0\n"
    "      vertex 1 1 0\n"
    "    endloop\n"
    "  endfacet\n"
    "  facet normal 0 0 1\n"
    "    outer loop\n"
    "      vertex 0 0 0\n"
    "      vertex 1 1 0\n"
    "      vertex 0 1 2.5e-1\n"
    "    endloop\n"
    "  endfacet\n"
    "endsolid wedge\n";

TEST(StlReader, AsciiSharedCornersAreWelded) {
  const auto dir = scratch_dir();
  const Mesh m = io::read_stl(write_text(dir / "two.stl", kAsciiStl));
  simready::validate_structure(m);
  ASSERT_EQ(m.num_faces(), 2u);
  EXPECT_EQ(m.points.size(), 4u);  // 6 corners, 2 shared positions
  EXPECT_EQ(m.corner_point[0], m.corner_point[3]);
  EXPECT_EQ(m.corner_point[2], m.corner_point[4]);
  EXPECT_EQ(corner_position(m, 5), Vec3(0, 1, 0.25));
  EXPECT_EQ(m.part_names, std::vector<std::string>{"wedge"});
  EXPECT_FALSE(m.face_has_uv(0));
}

TEST(StlReader, AsciiWithoutNameUsesFileStemAndAnyCase) {
  const auto dir = scratch_dir();
  const std::string text =
      "SOLID\nFACET NORMAL 0 0 1\nOUTER LOOP\nVERTEX 0 0 0\nVERTEX 1 0 0\nVERTEX 0 1 0\nENDLOOP\nENDFACET\nENDSOLID\n";
  const Mesh m = io::read_stl(write_text(dir / "upper.stl", text));
  EXPECT_EQ(m.num_faces(), 1u);
  EXPECT_EQ(m.part_names, std::vector<std::string>{"upper"});
}

TEST(StlReader, AsciiSeveralSolidsBecomeParts) {
  const auto dir = scratch_dir();
  const std::string facet = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n";
  const std::string text = "solid body\n" + facet + "endsolid body\nsolid lid\n" + facet + facet + "endsolid lid\n";
  const Mesh m = io::read_stl(write_text(dir / "multi.stl", text));
  EXPECT_EQ(m.part_names, (std::vector<std::string>{"body", "lid"}));
  EXPECT_EQ(m.face_part, (std::vector<Index>{0, 1, 1}));
  EXPECT_EQ(m.points.size(), 3u);  // identical facets weld onto the same three points

  io::Warnings warnings;
  const Mesh open = io::read_stl(write_text(dir / "open.stl", "solid open\n" + facet), &warnings);
  EXPECT_EQ(open.num_faces(), 1u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("endsolid"), std::string::npos) << warnings[0];
}

std::string binary_stl(const std::string& header_text, const std::vector<std::array<float, 9>>& triangles,
                       std::uint32_t declared_count) {
  Bytes b;
  b.text(header_text).zeros(80 - header_text.size()).put<std::uint32_t>(declared_count);
  for (const auto& t : triangles) {
    b.put<float>(0).put<float>(0).put<float>(1);  // normal, ignored
    for (float v : t) b.put<float>(v);
    b.put<std::uint16_t>(0);
  }
  return b.str();
}

TEST(StlReader, BinaryTrianglesAreWelded) {
  const auto dir = scratch_dir();
  const std::vector<std::array<float, 9>> tris = {{0, 0, 0, 1, 0, 0, 1, 1, 0}, {0, 0, 0, 1, 1, 0, 0, 1, 0.5f}};
  const Mesh m = io::read_stl(write_text(dir / "bin.stl", binary_stl("exported by a test", tris, 2)));
  simready::validate_structure(m);
  ASSERT_EQ(m.num_faces(), 2u);
  EXPECT_EQ(m.points.size(), 4u);
  EXPECT_EQ(corner_position(m, 5), Vec3(0, 1, 0.5));
  EXPECT_EQ(m.part_names, std::vector<std::string>{"bin"});
}

TEST(StlReader, BinaryWhoseHeaderStartsWithSolid) {
  const auto dir = scratch_dir();
  const Mesh m = io::read_stl(
      write_text(dir / "solid_header.stl", binary_stl("solid but actually binary", {{0, 0, 0, 2, 0, 0, 0, 2, 0}}, 1)));
  ASSERT_EQ(m.num_faces(), 1u);
  EXPECT_EQ(m.points.size(), 3u);
  EXPECT_EQ(corner_position(m, 1), Vec3(2, 0, 0));
}

TEST(StlReader, TruncatedBinaryNamesExpectedAndActualSize) {
  const auto dir = scratch_dir();
  // Declares 3 triangles (84 + 150 = 234 bytes) but carries 2 (184 bytes).
  const std::vector<std::array<float, 9>> tris = {{0, 0, 0, 1, 0, 0, 1, 1, 0}, {0, 0, 0, 1, 1, 0, 0, 1, 0}};
  const std::string path = write_text(dir / "short.stl", binary_stl("x", tris, 3));
  expect_input_error([&] { io::read_stl(path); }, path, {"truncated binary STL", "3 triangles", "234", "184"});
  // A truncated binary file that begins with "solid" must be recognised as binary too.
  const std::string solid_path = write_text(dir / "short_solid.stl", binary_stl("solid x", tris, 3));
  expect_input_error([&] { io::read_stl(solid_path); }, solid_path, {"truncated binary STL", "234", "184"});
  const std::string tiny = write_text(dir / "tiny.stl", std::string(40, '\x01'));
  expect_input_error([&] { io::read_stl(tiny); }, tiny, {"40 bytes", "84"});
}

TEST(StlReader, AsciiErrorsNameTheLine) {
  const auto dir = scratch_dir();
  const std::string head = "solid s\nfacet normal 0 0 1\nouter loop\n";
  struct Case {
    std::string name, text;
    long line;
    std::string fragment;
  };
  const Case cases[] = {
      {"bad_number", head + "vertex 0 0 0\nvertex 1 x 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n", 5,
       "malformed number 'x'"},
      {"nan", head + "vertex 0 0 0\nvertex 1 0 0\nvertex NaN 1 0\nendloop\nendfacet\nendsolid\n", 6, "NaN or infinite"},
      {"keyword", "solid s\nfacet normal 0 0 1\nouter lop\n", 3, "expected 'loop', found 'lop'"},
      {"inside", head + "vertex 0 0 0\nvertex 1 0 0\n", 5, "file ends inside a facet"},
      {"two_vertices", head + "vertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n", 6, "facet has 2 vertices"},
      {"junk", "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
               "face\n",
       9, "expected 'facet' or 'endsolid'"},
  };
  for (const Case& c : cases) {
    const std::string path = write_text(dir / (c.name + ".stl"), c.text);
    SCOPED_TRACE(c.name);
    expect_input_error([&] { io::read_stl(path); }, path, {at_line(path, c.line), c.fragment});
  }
}

TEST(StlReader, BinaryNanCoordinate) {
  const auto dir = scratch_dir();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::string path =
      write_text(dir / "nan.stl", binary_stl("x", {{0, 0, 0, 1, 0, 0, 1, 1, 0}, {0, 0, 0, 1, nan, 0, 0, 1, 0}}, 2));
  expect_input_error([&] { io::read_stl(path); }, path, {"triangle 1", "NaN or infinite"});
}

TEST(StlReader, NoFaces) {
  const auto dir = scratch_dir();
  const std::string ascii = write_text(dir / "empty_ascii.stl", "solid empty\nendsolid empty\n");
  expect_input_error([&] { io::read_stl(ascii); }, ascii, {"no faces"});
  const std::string binary = write_text(dir / "empty_binary.stl", binary_stl("x", {}, 0));
  expect_input_error([&] { io::read_stl(binary); }, binary, {"no faces"});
}

// ----------------------------------------------------------------------------------------- OFF

const char* kCubeOff =
    "# a unit cube\n"
    "OFF\n"
    "# counts follow\n"
    "8 6 12\n"
    "0 0 0   # v0\n"
    "1 0 0\n"
    "1 1 0\n"
    "0 1 0\n"
    "0 0 1\n"
    "1 0 1\n"
    "1 1 1\n"
    "\n"
    "0 1 1\n"
    "4 0 3 2 1 255 0 0\n"  // per-face colour, ignored
    "4 4 5 6 7\n"
    "4 0 1 5 4\n"
    "4 1 2 6 5 0.5 0.5 0.5 1\n"
    "4 2 3 7 6\n"
    "4 3 0 4 7 # last\n";

TEST(OffReader, CubeWithCommentsBlankLinesAndFaceColours) {
  const auto dir = scratch_dir();
  const Mesh m = io::read_off(write_text(dir / "cube.off", kCubeOff));
  simready::validate_structure(m);
  ASSERT_EQ(m.points.size(), 8u);
  ASSERT_EQ(m.num_faces(), 6u);
  EXPECT_EQ(m.num_triangles_after_triangulation(), 12u);
  EXPECT_EQ(m.points[6], Vec3(1, 1, 1));
  EXPECT_EQ(m.points[7], Vec3(0, 1, 1));
  EXPECT_EQ(m.face_size(3), 4u);
  EXPECT_EQ(m.corner_point[12], 1u);
  EXPECT_EQ(m.part_names, std::vector<std::string>{"cube"});
  EXPECT_FALSE(m.face_has_uv(0));
}

TEST(OffReader, HeaderOnTheCountsLineAndVertexExtrasIgnored) {
  const auto dir = scratch_dir();
  const Mesh plain = io::read_off(write_text(dir / "inline.off", "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
  EXPECT_EQ(plain.num_faces(), 1u);
  EXPECT_EQ(plain.points[1], Vec3(1, 0, 0));
  // CNOFF: normal and RGBA after the position.
  const Mesh extras = io::read_off(write_text(
      dir / "cnoff.off", "CNOFF\n3 1 0\n0 0 0 0 0 1 1 0 0 1\n2 0 0 0 0 1 0 1 0 1\n0 2 0 0 0 1 0 0 1 1\n3 0 1 2\n"));
  EXPECT_EQ(extras.points[1], Vec3(2, 0, 0));
  EXPECT_EQ(extras.points[2], Vec3(0, 2, 0));
  EXPECT_TRUE(extras.uvs.empty());
}

TEST(OffReader, StoffTextureCoordinatesArePerVertexUvs) {
  const auto dir = scratch_dir();
  const Mesh m = io::read_off(write_text(dir / "tex.off", "STOFF\n4 2 0\n0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n"
                                                          "0 1 0 0 0.5\n3 0 1 2\n3 0 2 3\n"));
  simready::validate_structure(m);
  ASSERT_EQ(m.uvs.size(), 4u);
  EXPECT_EQ(m.uvs[3], Vec2(0, 0.5));
  EXPECT_EQ(m.corner_uv, m.corner_point);
}

TEST(OffReader, ErrorsNameTheLine) {
  const auto dir = scratch_dir();
  struct Case {
    std::string name, text;
    long line;
    std::string fragment;
  };
  const std::string head = "OFF\n3 1 0\n";
  const Case cases[] = {
      {"header", "PLY\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 1, "unknown header 'PLY'"},
      {"counts", "OFF\nthree 1 0\n", 2, "malformed counts"},
      {"bad_number", head + "0 0 0\n1 O 0\n0 1 0\n3 0 1 2\n", 4, "malformed number 'O'"},
      {"nan", head + "0 0 0\n1 0 0\n0 1 nan\n3 0 1 2\n", 5, "NaN or infinite"},
      {"short_vertex", head + "0 0 0\n1 0\n0 1 0\n3 0 1 2\n", 4, "vertex needs x y z"},
      {"index", head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", 6, "index 3 out of range (3 vertices)"},
      {"small_face", head + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", 6, "face has 2 vertices"},
      {"few_indices", head + "0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", 6, "declares 4 vertices but the line has 3"},
      {"bad_index", head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 two\n", 6, "malformed vertex index 'two'"},
      {"truncated_vertices", head + "0 0 0\n1 0 0\n", 4, "file ends after 2 of 3 vertices"},
      {"truncated_faces", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", 6, "file ends after 1 of 2 faces"},
      {"four_d", "4OFF\n3 1 0\n", 1, "only 3D"},
  };
  for (const Case& c : cases) {
    const std::string path = write_text(dir / (c.name + ".off"), c.text);
    SCOPED_TRACE(c.name);
    expect_input_error([&] { io::read_off(path); }, path, {at_line(path, c.line), c.fragment});
  }
}

TEST(OffReader, NoFaces) {
  const auto dir = scratch_dir();
  const std::string path = write_text(dir / "points.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n");
  expect_input_error([&] { io::read_off(path); }, path, {"no faces"});
}

// ---------------------------------------------------------------------------------------- glTF

/// tri.bin: positions (0,0,0) (1,0,0) (0,1,0); UVs (0,0) (1,0) (0,0.25); indices 0 1 2; bad indices 0 1 7.
std::string triangle_bin(float x1 = 1.0f) {
  Bytes b;
  const float positions[9] = {0, 0, 0, x1, 0, 0, 0, 1, 0};
  for (float v : positions) b.put<float>(v);
  const float uvs[6] = {0, 0, 1, 0, 0, 0.25f};
  for (float v : uvs) b.put<float>(v);
  b.put<std::uint16_t>(0).put<std::uint16_t>(1).put<std::uint16_t>(2).put<std::uint16_t>(0);
  b.put<std::uint16_t>(0).put<std::uint16_t>(1).put<std::uint16_t>(7).put<std::uint16_t>(0);
  return b.str();  // 76 bytes
}

/// Buffers, views and accessors for tri.bin: accessor 0 POSITION, 1 TEXCOORD_0, 2 indices,
/// 3 out-of-range indices, 4 a POSITION accessor claiming more elements than its view holds.
std::string triangle_buffers(const std::string& uri = "tri.bin") {
  return R"("buffers": [{"uri": ")" + uri + R"(", "byteLength": 76}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                  {"buffer": 0, "byteOffset": 36, "byteLength": 24},
                  {"buffer": 0, "byteOffset": 60, "byteLength": 6},
                  {"buffer": 0, "byteOffset": 68, "byteLength": 6}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},
                {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"},
                {"bufferView": 3, "componentType": 5123, "count": 3, "type": "SCALAR"},
                {"bufferView": 0, "componentType": 5126, "count": 30, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}])";
}

/// Writes name.gltf (and tri.bin) with \p body (scenes, nodes, meshes, materials) and the triangle buffers.
std::string write_triangle_gltf(const fs::path& dir, const std::string& name, const std::string& body,
                                float x1 = 1.0f) {
  write_text(dir / "tri.bin", triangle_bin(x1));
  return write_text(dir / (name + ".gltf"),
                    R"({"asset": {"version": "2.0"}, )" + body + ", " + triangle_buffers() + "}");
}

TEST(GltfReader, ExternalBufferTriangleWithUvMaterialAndNodeName) {
  const auto dir = scratch_dir();
  const std::string path = write_triangle_gltf(dir, "panel", R"(
    "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"name": "panel_node", "mesh": 0, "translation": [10, 0, 0]}],
    "meshes": [{"name": "panel_mesh", "primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
    "materials": [{"name": "steel"}])");
  io::Warnings warnings;
  const Mesh m = io::read_gltf(path, &warnings);
  simready::validate_structure(m);
  ASSERT_EQ(m.num_faces(), 1u);
  EXPECT_EQ(corner_position(m, 0), Vec3(10, 0, 0));
  EXPECT_EQ(corner_position(m, 1), Vec3(11, 0, 0));
  EXPECT_EQ(corner_position(m, 2), Vec3(10, 1, 0));
  ASSERT_TRUE(m.face_has_uv(0));
  EXPECT_EQ(corner_uv(m, 1), Vec2(1, 1));     // v flipped: 1 - 0
  EXPECT_EQ(corner_uv(m, 2), Vec2(0, 0.75));  // 1 - 0.25
  EXPECT_EQ(m.part_names, std::vector<std::string>{"panel_node"});
  EXPECT_EQ(m.material_names, std::vector<std::string>{"steel"});
  EXPECT_EQ(m.face_material[0], 0u);
}

TEST(GltfReader, InstancedMeshGetsOnePartPerNodeAndFallbackNames) {
  const auto dir = scratch_dir();
  const std::string path = write_triangle_gltf(dir, "wheels", R"(
    "scenes": [{"nodes": [0, 1, 2]}],
    "nodes": [{"mesh": 0}, {"mesh": 0, "translation": [0, 0, 3]}, {"mesh": 1}],
    "meshes": [{"name": "wheel", "primitives": [{"attributes": {"POSITION": 0}, "indices": 2, "material": 0},
                                                {"attributes": {"POSITION": 0}, "material": 0}]},
               {"primitives": [{"attributes": {"POSITION": 0}}]}],
    "materials": [{}])");
  const Mesh m = io::read_gltf(path);
  simready::validate_structure(m);
  EXPECT_EQ(m.part_names, (std::vector<std::string>{"wheel", "wheel_2", "mesh_1"}));
  ASSERT_EQ(m.num_faces(), 5u);  // two primitives per wheel node, one for mesh 1
  EXPECT_EQ(m.face_part, (std::vector<Index>{0, 0, 1, 1, 2}));
  EXPECT_EQ(m.material_names, std::vector<std::string>{"material_0"});
  EXPECT_EQ(m.face_material[4], kNone);
  EXPECT_EQ(corner_position(m, 6), Vec3(0, 0, 3));
  EXPECT_EQ(m.points.size(), 15u);  // every primitive appends its own points
}

TEST(GltfReader, MeshesWithoutNodesAndSparseAccessors) {
  const auto dir = scratch_dir();
  // No nodes: meshes are read untransformed. Accessor 5 patches element 0 of the positions with
  // (1,0,0) taken from element 1; accessor 6 has no base data (zeros) and the same patch.
  const std::string sparse = R"("sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5123},
                                            "values": {"bufferView": 0, "byteOffset": 12}})";
  std::string buffers = triangle_buffers();
  buffers.insert(buffers.rfind(']'),
                 R"(, {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", )" + sparse +
                     R"(}, {"componentType": 5126, "count": 3, "type": "VEC3", )" + sparse + "}");
  write_text(dir / "tri.bin", triangle_bin());
  const std::string path = write_text(dir / "sparse.gltf", R"({"asset": {"version": "2.0"},
    "meshes": [{"name": "patched", "primitives": [{"attributes": {"POSITION": 5}, "indices": 2}]},
               {"primitives": [{"attributes": {"POSITION": 6}, "indices": 2}]}], )" + buffers + "}");
  const Mesh m = io::read_gltf(path);
  ASSERT_EQ(m.num_faces(), 2u);
  EXPECT_EQ(m.part_names, (std::vector<std::string>{"patched", "mesh_1"}));
  EXPECT_EQ(corner_position(m, 0), Vec3(1, 0, 0));
  EXPECT_EQ(corner_position(m, 1), Vec3(1, 0, 0));
  EXPECT_EQ(corner_position(m, 2), Vec3(0, 1, 0));
  EXPECT_EQ(corner_position(m, 3), Vec3(1, 0, 0));
  EXPECT_EQ(corner_position(m, 4), Vec3(0, 0, 0));
  EXPECT_EQ(corner_position(m, 5), Vec3(0, 0, 0));
}

/// A GLB container: JSON chunk padded with spaces, BIN chunk padded with zeros.
std::string glb(std::string json, std::string bin) {
  while (json.size() % 4) json += ' ';
  while (bin.size() % 4) bin += '\0';
  Bytes b;
  b.text("glTF").put<std::uint32_t>(2).put<std::uint32_t>(static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  b.put<std::uint32_t>(static_cast<std::uint32_t>(json.size())).text("JSON").text(json);
  b.put<std::uint32_t>(static_cast<std::uint32_t>(bin.size())).text("BIN").put<std::uint8_t>(0).text(bin);
  return b.str();
}

TEST(GltfReader, GlbMirroringTransformReversesWinding) {
  const auto dir = scratch_dir();
  std::string buffers = triangle_buffers();
  buffers.replace(buffers.find(R"("uri": "tri.bin", )"), std::string(R"("uri": "tri.bin", )").size(), "");
  const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1], "children": [1]},
              {"scale": [-1, 1, 1], "mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 2}]}], )" +
                           buffers + "}";
  const std::string path = write_text(dir / "mirror.glb", glb(json, triangle_bin()));
  const Mesh m = io::read_gltf(path);
  simready::validate_structure(m);
  ASSERT_EQ(m.num_faces(), 1u);
  // Triangle 0 1 2 mirrored in x and moved to z = 5, emitted as 0 2 1 to keep it facing outwards.
  EXPECT_EQ(corner_position(m, 0), Vec3(0, 0, 5));
  EXPECT_EQ(corner_position(m, 1), Vec3(0, 1, 5));
  EXPECT_EQ(corner_position(m, 2), Vec3(-1, 0, 5));
  EXPECT_FALSE(m.face_has_uv(0));
  EXPECT_EQ(m.face_material[0], kNone);
  EXPECT_EQ(m.part_names, std::vector<std::string>{"mesh_0"});
}

TEST(GltfReader, InterleavedNormalizedUvStripFanAndSkippedPoints) {
  const auto dir = scratch_dir();
  // One view, stride 16: float x y z then normalized ushort u v.
  Bytes b;
  const float positions[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  const std::uint16_t uvs[4][2] = {{0, 0}, {65535, 0}, {0, 65535}, {65535, 65535}};
  for (int i = 0; i < 4; ++i) {
    for (float v : positions[i]) b.put<float>(v);
    b.put<std::uint16_t>(uvs[i][0]).put<std::uint16_t>(uvs[i][1]);
  }
  b.put<std::uint8_t>(0).put<std::uint8_t>(1).put<std::uint8_t>(2).put<std::uint8_t>(3);  // fan indices at 64
  write_text(dir / "strip.bin", b.str());
  const std::string path = write_text(dir / "strip.gltf", R"({"asset": {"version": "2.0"},
    "scenes": [{"nodes": [0]}], "nodes": [{"name": "strips", "mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "mode": 5},
                               {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "mode": 6},
                               {"attributes": {"POSITION": 0}, "mode": 0}]}],
    "buffers": [{"uri": "strip.bin", "byteLength": 68}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 64, "byteStride": 16},
                    {"buffer": 0, "byteOffset": 64, "byteLength": 4}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                  {"bufferView": 0, "byteOffset": 12, "componentType": 5123, "normalized": true, "count": 4, "type": "VEC2"},
                  {"bufferView": 1, "componentType": 5121, "count": 4, "type": "SCALAR"}]})");
  io::Warnings warnings;
  const Mesh m = io::read_gltf(path, &warnings);
  simready::validate_structure(m);
  ASSERT_EQ(m.num_faces(), 4u);
  EXPECT_EQ(m.part_names, std::vector<std::string>{"strips"});
  EXPECT_EQ(m.points.size(), 8u);
  // Strip: (0 1 2), (1 3 2); fan: (1 2 0), (2 3 0) — local indices, the fan's points start at 4.
  EXPECT_EQ(m.corner_point, (std::vector<Index>{0, 1, 2, 1, 3, 2, 5, 6, 4, 6, 7, 4}));
  EXPECT_EQ(corner_uv(m, 1), Vec2(1, 1));  // (65535, 0) normalized, v flipped
  EXPECT_EQ(corner_uv(m, 4), Vec2(1, 0));  // (65535, 65535)
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("mode 0"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("skipped"), std::string::npos) << warnings[0];
}

TEST(GltfReader, Errors) {
  const auto dir = scratch_dir();
  const std::string tri_mesh = R"("meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 2}]}])";
  const std::string index_path = write_triangle_gltf(dir, "index", R"("nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 3}]}])");
  expect_input_error([&] { io::read_gltf(index_path); }, index_path, {"index 7 out of range (3 vertices)"});

  const std::string bounds_path = write_triangle_gltf(dir, "bounds", R"("nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 4}}]}])");
  expect_input_error([&] { io::read_gltf(bounds_path); }, bounds_path, {"exceeds buffer view"});

  const std::string points_path = write_triangle_gltf(dir, "points", R"("nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "mode": 0}]}])");
  expect_input_error([&] { io::read_gltf(points_path); }, points_path, {"no faces"});

  const std::string cycle_path = write_triangle_gltf(dir, "cycle", R"("scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0, "children": [1]}, {"children": [0]}], )" + tri_mesh);
  expect_input_error([&] { io::read_gltf(cycle_path); }, cycle_path, {"reached twice"});

  const std::string nan_path = write_triangle_gltf(dir, "nan", R"("nodes": [{"mesh": 0}], )" + tri_mesh,
                                                   std::numeric_limits<float>::quiet_NaN());
  expect_input_error([&] { io::read_gltf(nan_path); }, nan_path, {"NaN or infinite"});

  const std::string json_path = write_text(dir / "broken.gltf", "{ \"asset\": { \"version\": ");
  expect_input_error([&] { io::read_gltf(json_path); }, json_path, {"cannot load glTF"});

  const std::string missing_path = write_text(dir / "missing_buffer.gltf", R"({"asset": {"version": "2.0"},
    "nodes": [{"mesh": 0}], )" + tri_mesh + ", " + triangle_buffers("nowhere.bin") + "}");
  expect_input_error([&] { io::read_gltf(missing_path); }, missing_path, {"cannot load glTF"});

  const std::string glb_path = write_text(dir / "truncated.glb", glb(R"({"asset": {"version": "2.0"}})", "").substr(0, 18));
  expect_input_error([&] { io::read_gltf(glb_path); }, glb_path, {"cannot load glTF"});
}

// ---------------------------------------------------------------------------------- real models

struct RealModel {
  const char* path;
  std::size_t triangles;
};

class OffRealModels : public ::testing::TestWithParam<RealModel> {};

TEST_P(OffRealModels, LoadWithTheKnownTriangleCount) {
  SIMREADY_REQUIRE_MODEL(path, GetParam().path);
  const Mesh m = io::read_off(path);
  simready::validate_structure(m);
  EXPECT_EQ(m.num_triangles_after_triangulation(), GetParam().triangles);
  EXPECT_EQ(m.part_names.size(), 1u);
}

INSTANTIATE_TEST_SUITE_P(Data, OffRealModels,
                         ::testing::Values(RealModel{"anatomical_nouv/cgal_femur.off", 7798},
                                           RealModel{"anatomical_nouv/cgal_bones.off", 4204},
                                           RealModel{"broken_nouv/cgal_mannequin-devil.off", 25888},
                                           RealModel{"broken_nouv/cgal_elephant-with-holes.off", 4463}),
                         [](const ::testing::TestParamInfo<RealModel>& info) {
                           return ::simready::test::test_name_from_path(info.param.path);
                         });

TEST(StlRealModel, OpenscadBackToBackTetrahedra) {
  SIMREADY_REQUIRE_MODEL(path, "broken_nouv/openscad_issue1580-back-to-back.stl");
  const Mesh m = io::read_stl(path);
  simready::validate_structure(m);
  EXPECT_EQ(m.num_faces(), 10u);
  // Welded: two tetrahedra sharing an edge have far fewer than 30 distinct corners.
  EXPECT_LT(m.points.size(), 30u);
}

TEST(GltfRealModel, CesiumMilkTruck) {
  SIMREADY_REQUIRE_MODEL(path, "classic_uv/CesiumMilkTruck.glb");
  io::Warnings warnings;
  const Mesh m = io::read_gltf(path, &warnings);
  simready::validate_structure(m);
  EXPECT_GE(m.part_names.size(), 2u);
  std::size_t with_uv = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f) with_uv += m.face_has_uv(f);
  EXPECT_GT(with_uv, 0u);
  EXPECT_LT(with_uv, m.num_faces());  // glass and window trim have no TEXCOORD_0
  // The data README's 2856 counts each mesh once (truck 2088 + wheels 768); the scene instances
  // the wheel mesh on two nodes, so reading the scene gives 2088 + 2 * 768.
  EXPECT_EQ(m.num_triangles_after_triangulation(), 3624u);
  EXPECT_EQ(m.part_names, (std::vector<std::string>{"Cesium_Milk_Truck", "Wheels", "Wheels_2"}));
  EXPECT_EQ(m.material_names.size(), 4u);
  for (const Vec2& uv : m.uvs) {
    EXPECT_GE(uv.y(), 0.0);
    EXPECT_LE(uv.y(), 1.0);
  }
}

}  // namespace
