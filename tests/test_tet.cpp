// The volume mesh: tet quality figures, TetGen on closed surfaces (and its refusals), the four
// tet-mesh formats, and the `tetrahedralize` and `simulate` commands.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"
#include "simready/pipeline/convert.hpp"
#include "simready/tet/tet_io.hpp"
#include "simready/tet/tet_mesh.hpp"
#include "simready/tet/tetrahedralize.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

namespace fs = std::filesystem;
using simready::test::read_text;
using simready::test::run_cli;
using simready::test::scratch_dir;

namespace simready {
namespace {

const std::string kExample = std::string(SIMREADY_EXAMPLES_DIR) + "/capsules.obj";

/// The box's boundary as a surface mesh of one part, with only the points it uses.
Mesh surface_of(const tet::TetMesh& m, const std::string& part) {
  Mesh s;
  std::vector<Index> local(m.points.size(), kNone);
  for (const Triangle& t : m.boundary)
    for (Index p : t) local[p] = 0;
  for (std::size_t p = 0; p < m.points.size(); ++p)
    if (local[p] == 0) {
      local[p] = static_cast<Index>(s.points.size());
      s.points.push_back(m.points[p]);
    }
  const Index p = s.part_index(part);
  for (const Triangle& t : m.boundary) {
    const Index c[3] = {local[t[0]], local[t[1]], local[t[2]]};
    s.add_face(c, nullptr, 3, p, kNone);
  }
  return s;
}

TEST(TetQuality, RegularTetrahedron) {
  const Vec3 a(1, 1, 1), b(1, -1, -1), c(-1, 1, -1), d(-1, -1, 1);
  for (double angle : tet::dihedral_angles(a, b, c, d)) EXPECT_NEAR(angle * 180 / M_PI, 70.528779, 1e-5);
  EXPECT_NEAR(tet::radius_edge_ratio(a, b, c, d), std::sqrt(3.0 / 8.0), 1e-12);
  // A sliver: four nearly coplanar points have a dihedral angle near 180 degrees.
  const auto sliver = tet::dihedral_angles(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 1e-3));
  EXPECT_GT(*std::max_element(sliver.begin(), sliver.end()) * 180 / M_PI, 179.0);
}

TEST(TetMesh, BoxMeshFillsTheBoxAndItsBoundaryIsFound) {
  tet::TetMesh m = tet::box_mesh(Vec3(0, 0, 0), Vec3(2, 1, 0.5), {4, 3, 2});
  EXPECT_EQ(m.tets.size(), 6u * 24);
  const tet::TetQuality q = tet::measure_tet_quality(m);
  EXPECT_NEAR(q.tet_volume, 1.0, 1e-12);
  EXPECT_NEAR(q.surface_volume, 1.0, 1e-12);
  EXPECT_EQ(q.non_positive_tets, 0u);
  const std::size_t boundary = m.boundary.size();
  EXPECT_EQ(boundary, 4u * (4 * 3 + 3 * 2 + 4 * 2));
  tet::compute_boundary(m);
  EXPECT_EQ(m.boundary.size(), boundary);
  EXPECT_NEAR(tet::enclosed_volume(m.points, m.boundary), 1.0, 1e-12);  // found outward
}

TEST(Tetrahedralize, ClosedSurfaceFillsWithTheSameVolume) {
  const tet::TetMesh box = tet::box_mesh(Vec3(0, 0, 0), Vec3(1, 2, 3), {3, 4, 5});
  Mesh s = surface_of(box, "block");
  const tet::PartsTetResult plain = tet::tetrahedralize_parts(s, {0.0, 0.0});
  ASSERT_TRUE(plain.ok()) << plain.failures.front();
  tet::TetOptions o;
  o.max_volume = 0.01;
  const tet::PartsTetResult r = tet::tetrahedralize_parts(s, o);
  ASSERT_TRUE(r.ok()) << r.failures.front();
  EXPECT_GT(r.mesh.tets.size(), 2 * plain.mesh.tets.size());  // the volume bound refines the inside
  const tet::TetQuality q = tet::measure_tet_quality(r.mesh);
  EXPECT_NEAR(q.tet_volume, 6.0, 6e-9);
  EXPECT_LT(q.volume_relative_difference, 1e-9);
  EXPECT_LE(q.radius_edge_p50, 2.0);
  EXPECT_EQ(r.mesh.region_names, std::vector<std::string>{"block"});
  EXPECT_EQ(r.report["parts"][0]["quality"]["tetrahedra"], r.mesh.tets.size());
  // The surface's points come first and unchanged (TetGen -Y), so surface UVs map to them.
  for (std::size_t p = 0; p < s.points.size(); ++p) ASSERT_EQ(r.mesh.points[p], s.points[p]);
}

TEST(Tetrahedralize, CavitiesStayEmpty) {
  // A hollow block: the inner shell faces into the hollow (inward). TetGen fills the hollow too;
  // those tets go, so the tet volume is the material's, 8 - 1.
  const tet::TetMesh outer = tet::box_mesh(Vec3(0, 0, 0), Vec3(2, 2, 2), {2, 2, 2});
  tet::TetMesh inner = tet::box_mesh(Vec3(0.5, 0.5, 0.5), Vec3(1.5, 1.5, 1.5), {1, 1, 1});
  for (Triangle& t : inner.boundary) std::swap(t[1], t[2]);
  Mesh s = surface_of(outer, "hollow");
  const Mesh cavity = surface_of(inner, "hollow");
  const Index offset = static_cast<Index>(s.points.size());
  s.points.insert(s.points.end(), cavity.points.begin(), cavity.points.end());
  for (std::size_t f = 0; f < cavity.num_faces(); ++f) {
    const Index c[3] = {cavity.corner_point[3 * f] + offset, cavity.corner_point[3 * f + 1] + offset,
                        cavity.corner_point[3 * f + 2] + offset};
    s.add_face(c, nullptr, 3, 0, kNone);
  }
  tet::TetOptions o;
  o.max_volume = 0.01;  // Steiner points inside the hollow too, which must go with its tets
  const tet::PartsTetResult r = tet::tetrahedralize_parts(s, o);
  ASSERT_TRUE(r.ok()) << r.failures.front();
  const tet::TetQuality q = tet::measure_tet_quality(r.mesh);
  EXPECT_NEAR(q.tet_volume, 7.0, 1e-9);
  EXPECT_NEAR(q.surface_volume, 7.0, 1e-9);
  std::vector<char> used(r.mesh.points.size(), 0);
  for (const tet::Tet& t : r.mesh.tets)
    for (Index p : t) used[p] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0) << "no point without a tet";
}

TEST(Tetrahedralize, RefusesOpenAndInwardSurfacesNamingThePart) {
  const tet::TetMesh box = tet::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1), {2, 2, 2});
  Mesh open = surface_of(box, "lid_off");
  open.face_start.resize(open.face_start.size() - 2);  // two triangles missing
  open.corner_point.resize(open.corner_point.size() - 6);
  open.corner_uv.resize(open.corner_uv.size() - 6);
  open.face_part.resize(open.face_part.size() - 2);
  open.face_material.resize(open.face_material.size() - 2);
  tet::PartsTetResult r = tet::tetrahedralize_parts(open, {});
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_NE(r.failures[0].find("lid_off"), std::string::npos) << r.failures[0];
  EXPECT_NE(r.failures[0].find("4 open"), std::string::npos) << r.failures[0];
  tet::TetMesh flipped = box;
  for (Triangle& t : flipped.boundary) std::swap(t[1], t[2]);
  r = tet::tetrahedralize_parts(surface_of(flipped, "inside_out"), {});
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_NE(r.failures[0].find("inward"), std::string::npos) << r.failures[0];
}

TEST(TetIo, VtuRoundTripKeepsPointsTetsPartsAndNames) {
  const fs::path dir = scratch_dir();
  tet::TetMesh a = tet::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1), {2, 1, 1}, "left; \"odd\" <name> 50%");
  a.append(tet::box_mesh(Vec3(2, 0, 0), Vec3(3, 1, 1), {1, 1, 1}, "right"));
  const std::string path = (dir / "two.vtu").string();
  tet::write_tet_mesh(a, path);
  const tet::TetMesh b = tet::read_vtu(path);
  EXPECT_EQ(b.points, a.points);
  ASSERT_EQ(b.tets.size(), a.tets.size());
  for (std::size_t t = 0; t < a.tets.size(); ++t) EXPECT_EQ(b.tets[t], a.tets[t]);
  EXPECT_EQ(b.tet_region, a.tet_region);
  EXPECT_EQ(b.region_names, a.region_names);
  EXPECT_EQ(b.boundary.size(), a.boundary.size());
  EXPECT_NEAR(tet::measure_tet_quality(b).surface_volume, 2.0, 1e-12);
  // ASCII VTU as ParaView writes it reads too.
  const std::string ascii = simready::test::write_text(dir / "ascii.vtu", R"(<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">
  <UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="1">
    <Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>
    <Cells><DataArray type="Int32" Name="connectivity" format="ascii">0 2 1 3</DataArray>
      <DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
      <DataArray type="UInt8" Name="types" format="ascii">10</DataArray></Cells>
  </Piece></UnstructuredGrid></VTKFile>)");
  const tet::TetMesh c = tet::read_vtu(ascii);
  ASSERT_EQ(c.tets.size(), 1u);
  EXPECT_GT(tet::tet_volume(c, 0), 0.0);  // reoriented
  EXPECT_EQ(c.boundary.size(), 4u);
}

TEST(TetIo, BadVtuIsRefusedWithTheReason) {
  const fs::path dir = scratch_dir();
  auto refused = [&](const std::string& text, const std::string& why) {
    const std::string path = simready::test::write_text(dir / "bad.vtu", text);
    try {
      tet::read_vtu(path);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.vtu"), std::string::npos) << e.what();
    }
  };
  refused("solid x\nendsolid\n", "not a VTK XML file");
  const std::string head = R"(<VTKFile type="UnstructuredGrid"><UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="1">
    <Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points><Cells>)";
  refused(head + R"(<DataArray type="Int32" Name="connectivity" format="ascii">0 1 2</DataArray>
      <DataArray type="Int32" Name="offsets" format="ascii">3</DataArray>
      <DataArray type="UInt8" Name="types" format="ascii">5</DataArray></Cells></Piece></UnstructuredGrid></VTKFile>)",
          "has no tetrahedra");
  refused(head + R"(<DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 9</DataArray>
      <DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
      <DataArray type="UInt8" Name="types" format="ascii">10</DataArray></Cells></Piece></UnstructuredGrid></VTKFile>)",
          "names point 9 of 4");
  refused(head + R"(<DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3 4 5 6 7</DataArray>
      <DataArray type="Int32" Name="offsets" format="ascii">8</DataArray>
      <DataArray type="UInt8" Name="types" format="ascii">12</DataArray></Cells></Piece></UnstructuredGrid></VTKFile>)",
          "only tetrahedra");
  refused(R"(<VTKFile type="UnstructuredGrid" compressor="vtkZLibDataCompressor"><UnstructuredGrid/></VTKFile>)", "compressed");
}

TEST(TetIo, MshMeditAndTetgenFilesCarryEveryElementAndRegion) {
  const fs::path dir = scratch_dir();
  tet::TetMesh m = tet::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1), {1, 1, 1}, "a");
  m.append(tet::box_mesh(Vec3(2, 0, 0), Vec3(3, 1, 1), {2, 1, 1}, "b"));
  const std::size_t tets = m.tets.size(), faces = m.boundary.size(), points = m.points.size();
  tet::write_tet_mesh(m, (dir / "m.msh").string());
  std::ifstream msh(dir / "m.msh");
  std::string line;
  std::getline(msh, line);
  EXPECT_EQ(line, "$MeshFormat");
  std::getline(msh, line);
  EXPECT_EQ(line, "4.1 0 8");
  const std::string text = read_text(dir / "m.msh");
  EXPECT_NE(text.find("3 2 \"b\""), std::string::npos);
  EXPECT_NE(text.find("$Elements\n4 " + std::to_string(tets + faces) + " 1 " + std::to_string(tets + faces)), std::string::npos);
  EXPECT_NE(text.find("$Nodes\n2 " + std::to_string(points) + " 1 " + std::to_string(points)), std::string::npos);
  EXPECT_NE(text.find("3 2 4 12\n"), std::string::npos);  // region b's block: 12 tets of type 4

  tet::write_tet_mesh(m, (dir / "m.mesh").string());
  const std::string medit = read_text(dir / "m.mesh");
  EXPECT_NE(medit.find("Tetrahedra\n" + std::to_string(tets) + "\n"), std::string::npos);
  EXPECT_NE(medit.find("Triangles\n" + std::to_string(faces) + "\n"), std::string::npos);
  EXPECT_NE(medit.find("Vertices\n" + std::to_string(points) + "\n"), std::string::npos);

  tet::write_tet_mesh(m, (dir / "m.node").string());
  std::ifstream ele(dir / "m.ele");
  std::getline(ele, line);  // comment with the region names
  EXPECT_NE(line.find("2=b"), std::string::npos);
  std::size_t count = 0, per = 0, attributes = 0;
  ele >> count >> per >> attributes;
  EXPECT_EQ(count, tets);
  EXPECT_EQ(per, 4u);
  EXPECT_EQ(attributes, 1u);
  EXPECT_TRUE(fs::exists(dir / "m.face"));
  EXPECT_THROW(tet::write_tet_mesh(m, (dir / "m.stl").string()), InputError);
}

TEST(TetIo, AnIndependentReaderReadsEveryFormat) {
  // meshio (Debian's python3-meshio, installed by make's set-up) reads what we write: the same
  // points, tets, boundary triangles and parts.
  if (std::system("/usr/bin/python3 -c 'import meshio' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "python3-meshio is not installed (scripts/install-deps.sh installs it)";
  const fs::path dir = scratch_dir();
  tet::TetMesh m = tet::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1), {2, 1, 1}, "a");
  m.append(tet::box_mesh(Vec3(2, 0, 0), Vec3(3, 1, 1), {1, 2, 1}, "b"));
  for (const char* ext : {"vtu", "msh", "mesh", "node"}) tet::write_tet_mesh(m, (dir / (std::string("m.") + ext)).string());
  const std::string script = simready::test::write_text(dir / "read.py", R"(import json, sys, meshio
out = {}
for ext in ["vtu", "msh", "mesh", "node"]:
    m = meshio.read(sys.argv[1] + "/m." + ext, file_format={"node": "tetgen"}.get(ext))
    out[ext] = {"points": len(m.points),
                "tetra": sum(len(c.data) for c in m.cells if c.type == "tetra"),
                "triangle": sum(len(c.data) for c in m.cells if c.type == "triangle"),
                "names": sorted(k for k in m.field_data)}
print(json.dumps(out))
)");
  const std::string out = (dir / "out.json").string();
  ASSERT_EQ(std::system(("/usr/bin/python3 '" + script + "' '" + dir.string() + "' > '" + out + "'").c_str()), 0);
  const nlohmann::json j = nlohmann::json::parse(read_text(out));
  for (const char* ext : {"vtu", "msh", "mesh", "node"}) {
    SCOPED_TRACE(ext);
    EXPECT_EQ(j[ext]["points"], m.points.size());
    EXPECT_EQ(j[ext]["tetra"], m.tets.size());
  }
  EXPECT_EQ(j["msh"]["triangle"], m.boundary.size());
  EXPECT_EQ(j["mesh"]["triangle"], m.boundary.size());
  EXPECT_EQ(j["msh"]["names"], (std::vector<std::string>{"a", "a_surface", "b", "b_surface"}));
}

TEST(TetCli, TetrahedralizeAndSimulateTheExample) {
  const fs::path dir = scratch_dir();
  const std::string surface = (dir / "caps.obj").string(), vtu = (dir / "caps.vtu").string();
  auto r = run_cli("convert '" + kExample + "' -o '" + surface + "' --uv-transfer none -q --tet '" + (dir / "direct.msh").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("tet mesh"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "direct.msh"));
  r = run_cli("tetrahedralize '" + surface + "' -o '" + vtu + "' --tet-quality 1.5 --report '" + (dir / "t.json").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json t = nlohmann::json::parse(read_text(dir / "t.json"));
  EXPECT_EQ(t["switches"], "pYzq1.5");
  EXPECT_EQ(t["parts"].size(), 2u);
  EXPECT_LT(t["total"]["volume_relative_difference"].get<double>(), 1e-6);
  const tet::TetMesh volume = tet::read_vtu(vtu);
  std::vector<std::string> names = volume.region_names;
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"capsule_a", "capsule_b"}));

  r = run_cli("simulate '" + vtu + "' --steps 5 --fix-part capsule_b -o '" + (dir / "frames").string() + "' --report '" +
              (dir / "s.json").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("simulation ready"), std::string::npos) << r.out;
  const nlohmann::json s = nlohmann::json::parse(read_text(dir / "s.json"));
  EXPECT_EQ(s["steps"].size(), 6u);
  EXPECT_TRUE(s["simulation_ready"].get<bool>());
  EXPECT_GT(s["steps"][5]["kinetic_energy"].get<double>(), 0.0);  // capsule_a falls
  EXPECT_TRUE(fs::exists(dir / "frames" / "frame_00005.vtu"));
  const std::string pvd = read_text(dir / "frames" / "simulation.pvd");
  EXPECT_NE(pvd.find("file=\"frame_00005.vtu\""), std::string::npos);
  // A frame is a VTU with the displaced points.
  const tet::TetMesh last = tet::read_vtu((dir / "frames" / "frame_00005.vtu").string());
  EXPECT_EQ(last.tets.size(), volume.tets.size());
  EXPECT_NE(last.points, volume.points);
}

TEST(TetCli, BadInputExitsWith2AndNamesTheProblem) {
  const fs::path dir = scratch_dir();
  const tet::TetMesh box = tet::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1), {2, 2, 2});
  Mesh open = surface_of(box, "lid_off");
  open.face_start.pop_back();
  open.corner_point.resize(open.corner_point.size() - 3);
  open.corner_uv.resize(open.corner_uv.size() - 3);
  open.face_part.pop_back();
  open.face_material.pop_back();
  std::ofstream obj(dir / "open.obj");
  for (const Vec3& p : open.points) obj << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
  for (std::size_t f = 0; f < open.num_faces(); ++f)
    obj << "f " << open.corner_point[3 * f] + 1 << " " << open.corner_point[3 * f + 1] + 1 << " " << open.corner_point[3 * f + 2] + 1 << "\n";
  obj.close();
  const std::string out = (dir / "out.vtu").string();
  auto r = run_cli("tetrahedralize '" + (dir / "open.obj").string() + "' -o '" + out + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("open.obj"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("open"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = run_cli("tetrahedralize '" + (dir / "open.obj").string() + "' -o '" + (dir / "out.stl").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  r = run_cli("simulate '" + (dir / "open.obj").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("not a VTK XML file"), std::string::npos) << r.err;
  tet::write_tet_mesh(box, (dir / "box.vtu").string());
  r = run_cli("simulate '" + (dir / "box.vtu").string() + "' --fix-part nothere");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no part named 'nothere'"), std::string::npos) << r.err;
  r = run_cli("simulate '" + (dir / "box.vtu").string() + "' --fix-below -5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no point is fixed"), std::string::npos) << r.err;
  r = run_cli("simulate '" + (dir / "box.vtu").string() + "' --gravity 1,2");
  EXPECT_EQ(r.exit_code, 2);
  r = run_cli("simulate '" + (dir / "missing.vtu").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing.vtu"), std::string::npos) << r.err;
}

// Converted anatomy, 100 implicit steps under gravity: no tet may invert. Units as the models
// have them: the tongue is 3.1 units long (a 9 cm tongue at 3 cm per unit, soft tissue of 50 kPa);
// MakeHuman works in decimeters (a 1.66 m body, rubber-like 1 MPa so that it carries its weight
// standing on its fixed feet).
struct SimulationCase {
  const char* model;
  const char* simulate_options;
};

class TetSimulation : public ::testing::TestWithParam<SimulationCase> {};

TEST_P(TetSimulation, ConvertedModelRuns100StepsWithoutInversion) {
  SIMREADY_REQUIRE_MODEL(path, GetParam().model);
  const fs::path dir = scratch_dir();
  const std::string vtu = (dir / "model.vtu").string();
  auto r = run_cli("convert '" + path + "' -o '" + (dir / "model.obj").string() + "' -q --tet '" + vtu + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("simulate '" + vtu + "' --steps 100 " + GetParam().simulate_options + " -q --report '" +
              (dir / "s.json").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const nlohmann::json s = nlohmann::json::parse(read_text(dir / "s.json"));
  EXPECT_TRUE(s["simulation_ready"].get<bool>()) << s["verdict"];
  EXPECT_EQ(s["steps_run"], 100);
  EXPECT_EQ(s["max_inverted_tets"], 0);
  // No tet inverts. (The UV cut leaves a few needle triangles at seam junctions, whose thin tets
  // are the most compressed: the body's smallest ratio is a few percent.)
  EXPECT_GT(s["min_volume_ratio"].get<double>(), 0.0);
  EXPECT_LT(s["min_volume_ratio"].get<double>(), 1.0);  // it did deform
  double peak = 0;
  for (const auto& step : s["steps"]) peak = std::max(peak, step["kinetic_energy"].get<double>());
  EXPECT_GT(peak, 0.0);  // and move
}

INSTANTIATE_TEST_SUITE_P(
    Data, TetSimulation,
    ::testing::Values(SimulationCase{"anatomical_uv/sofa_tongue.obj", "--fix-bottom 0.2 --unit-scale 0.03 --young 5e4"},
                      SimulationCase{"anatomical_uv/makehuman_body_only_EXTRACTED.obj",
                                     "--fix-bottom 0.05 --unit-scale 0.1 --young 1e6"}),
    [](const auto& info) { return ::simready::test::test_name_from_path(info.param.model); });

}  // namespace
}  // namespace simready
