// Stage 2: source charts, the three transfer modes and their UV fidelity figures.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"
#include "simready/io/textures.hpp"
#include "simready/mesh/triangle_bvh.hpp"
#include "simready/mesh/triangulate.hpp"
#include "simready/metrics/uv_fidelity.hpp"
#include "simready/pipeline/convert.hpp"
#include "simready/uv/creases.hpp"
#include "simready/uv/source_face_maps.hpp"
#include "simready/uv/off_chart.hpp"
#include "simready/uv/onto_source.hpp"
#include "simready/uv/recut.hpp"
#include "simready/uv/slivers.hpp"
#include "simready/uv/source_atlas.hpp"
#include "simready/uv/transfer.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>

namespace fs = std::filesystem;
using namespace simready;
using simready::test::run_cli;
using simready::test::scratch_dir;

namespace {

/// A unit cube whose six faces are six UV charts (each face its own square of the atlas).
Mesh cube_with_six_charts() {
  Mesh m;
  m.part_names = {"cube"};
  for (int i = 0; i < 8; ++i) m.points.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  const Index quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int f = 0; f < 6; ++f) {
    Index uv[4];
    for (int k = 0; k < 4; ++k) {
      uv[k] = static_cast<Index>(m.uvs.size());
      m.uvs.emplace_back(f / 6.0 + (k == 1 || k == 2 ? 0.15 : 0.0), k >= 2 ? 0.15 : 0.0);
    }
    m.add_face(quads[f], uv, 4, 0, kNone);
  }
  return triangulate(m);
}

/// The unit cube with its four sides in one chart, a band wrapped around them (a quarter of the
/// texture's width per side, the band's seam on the edge x = y = 0), and a chart per cap.
Mesh cube_with_a_wrapped_band() {
  Mesh m;
  m.part_names = {"cube"};
  for (int i = 0; i < 8; ++i) m.points.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  const Index around[5] = {0, 1, 3, 2, 0};  // (0,0) (1,0) (1,1) (0,1) on z = 0, then back
  for (int k = 0; k <= 4; ++k)
    for (int z = 0; z < 2; ++z) m.uvs.emplace_back(k / 4.0, 0.5 * z);  // uv 2k + z
  for (int k = 0; k < 4; ++k) {
    const Index side[4] = {around[k], around[k + 1], static_cast<Index>(around[k + 1] + 4), static_cast<Index>(around[k] + 4)};
    const Index uv[4] = {static_cast<Index>(2 * k), static_cast<Index>(2 * k + 2), static_cast<Index>(2 * k + 3),
                         static_cast<Index>(2 * k + 1)};
    m.add_face(side, uv, 4, 0, kNone);
  }
  for (int cap = 0; cap < 2; ++cap) {
    const Index top[4] = {4, 5, 7, 6}, bottom[4] = {0, 2, 3, 1};
    Index uv[4];
    for (int k = 0; k < 4; ++k) {
      uv[k] = static_cast<Index>(m.uvs.size());
      m.uvs.emplace_back(0.5 * cap + (k == 1 || k == 2 ? 0.4 : 0.0), 0.6 + (k >= 2 ? 0.4 : 0.0));
    }
    m.add_face(cap ? top : bottom, uv, 4, 0, kNone);
  }
  return triangulate(m);
}

/// A torus (ring radius 1, tube radius 0.4) whose UVs are its (u, v) parameters: one island
/// whose two wrap seams (around the ring and around the tube) are slits closed into loops, with
/// no end an extension could start from. \p ring x \p tube quads.
Mesh torus_with_wrap_seams(int ring, int tube) {
  Mesh m;
  m.part_names = {"torus"};
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < ring; ++i)
    for (int j = 0; j < tube; ++j) {
      const double a = 2 * pi * i / ring, b = 2 * pi * j / tube;
      m.points.emplace_back((1 + 0.4 * std::cos(b)) * std::cos(a), (1 + 0.4 * std::cos(b)) * std::sin(a), 0.4 * std::sin(b));
    }
  for (int i = 0; i <= ring; ++i)
    for (int j = 0; j <= tube; ++j) m.uvs.emplace_back(double(i) / ring, double(j) / tube);
  auto point = [&](int i, int j) { return static_cast<Index>((i % ring) * tube + j % tube); };
  auto uv = [&](int i, int j) { return static_cast<Index>(i * (tube + 1) + j); };
  for (int i = 0; i < ring; ++i)
    for (int j = 0; j < tube; ++j) {
      const Index q[4] = {point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)};
      const Index t[4] = {uv(i, j), uv(i + 1, j), uv(i + 1, j + 1), uv(i, j + 1)};
      m.add_face(q, t, 4, 0, kNone);
    }
  return triangulate(m);
}

/// A flat target in z = 0: \p columns x 4 squares of side 0.2 from (x0, 0.1), two triangles
/// each, facing the way the atlas oriented the sheet under it (normal agreement picks the hosts).
struct FlatTarget {
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
};
FlatTarget flat_target(const uv::SourceAtlas& atlas, double x0, int columns) {
  FlatTarget g;
  for (int j = 0; j <= 4; ++j)
    for (int i = 0; i <= columns; ++i) g.points.emplace_back(x0 + 0.2 * i, 0.1 + 0.2 * j, 0.0);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < columns; ++i) {
      const Index a = Index(j * (columns + 1) + i), b = a + 1, c = a + columns + 2, d = a + columns + 1;
      g.triangles.push_back({a, b, c});
      g.triangles.push_back({a, c, d});
    }
  if (atlas.normal(atlas.locate(Vec3(-0.5, 0.5, 0)).triangle).z() < 0)
    for (Triangle& t : g.triangles) std::swap(t[1], t[2]);
  return g;
}

/// Appends triangle \p t of \p s's points to \p s in \p chart, its corners' UVs from that chart's
/// map at their closest points (normal +z).
void add_face_in_chart(uv::UVSurface& s, const uv::SourceAtlas& atlas, const Triangle& t, Index chart) {
  std::array<Vec2, 3> uv;
  for (int k = 0; k < 3; ++k) uv[k] = atlas.uv_at(atlas.locate(s.points[t[k]], Vec3::UnitZ(), chart));
  s.triangles.push_back(t);
  s.uvs.push_back(uv);
  s.chart.push_back(chart);
  s.created.push_back(0);
}

/// A roof z = -|x| over x in [-1, 1], y in [0, 1] (a 90-degree ridge along y), 20 x 10 quads in
/// one chart, its UVs the roof unfolded: u = 0.5 + x / 2, v = y.
Mesh roof_with_one_chart() {
  Mesh roof;
  roof.part_names = {"roof"};
  const int nx = 20, ny = 10;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = -1.0 + 2.0 * i / nx, y = double(j) / ny;
      roof.points.emplace_back(x, y, -std::abs(x));
      roof.uvs.emplace_back(0.5 + x / 2.0, y);  // arc length sqrt(2) |x| over the roof's 2 sqrt(2)
    }
  for (Index j = 0; j < ny; ++j)
    for (Index i = 0; i < nx; ++i) {
      const Index q[4] = {j * (nx + 1) + i, j * (nx + 1) + i + 1, (j + 1) * (nx + 1) + i + 1, (j + 1) * (nx + 1) + i};
      roof.add_face(q, q, 4, 0, kNone);
    }
  return triangulate(roof);
}

/// A flat sheet z = 0 over x in [-1, 1], y in [0, 1], 20 x 10 quads in one island whose texture
/// is mirrored about x = 0 without a seam: u = 0.25 + |x| / 4, v = y / 2, so the map folds over
/// along the midline.
Mesh sheet_with_a_mirrored_texture() {
  Mesh sheet;
  sheet.part_names = {"sheet"};
  const int nx = 20, ny = 10;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = -1.0 + 2.0 * i / nx, y = double(j) / ny;
      sheet.points.emplace_back(x, y, 0.0);
      sheet.uvs.emplace_back(0.25 + std::abs(x) / 4, y / 2);
    }
  for (Index j = 0; j < ny; ++j)
    for (Index i = 0; i < nx; ++i) {
      const Index q[4] = {j * (nx + 1) + i, j * (nx + 1) + i + 1, (j + 1) * (nx + 1) + i + 1, (j + 1) * (nx + 1) + i};
      sheet.add_face(q, q, 4, 0, kNone);
    }
  return triangulate(sheet);
}

/// The faces of part \p name of \p model as a model of its own (points and UVs shared, materials kept).
Mesh one_part(const Mesh& model, const std::string& name) {
  Mesh part = model;
  part.face_start = {0};
  part.corner_point.clear();
  part.corner_uv.clear();
  part.face_part.clear();
  part.face_material.clear();
  part.part_names = {name};
  for (std::size_t f = 0; f < model.num_faces(); ++f) {
    if (model.part_names[model.face_part[f]] != name) continue;
    part.add_face(&model.corner_point[model.face_begin(f)], &model.corner_uv[model.face_begin(f)], model.face_size(f), 0,
                  model.face_material[f]);
  }
  return part;
}

/// One sheet over the unit square in z = 0, facing up, its UVs 0.05 + 0.9 (x, y) (922 texels per
/// unit at 1024^2), as two triangles.
Mesh unit_sheet() {
  Mesh m;
  m.part_names = {"sheet"};
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      m.points.emplace_back(i, j, 0.0);
      m.uvs.emplace_back(0.05 + 0.9 * i, 0.05 + 0.9 * j);
    }
  const Index q[4] = {0, 1, 3, 2};
  m.add_face(q, q, 4, 0, kNone);
  return triangulate(m);
}

/// The figures' options for the synthetic sheets: a 1024^2 texture, sources matched within 1e-3.
/// Appends to \p target a triangle at \p corners (chart 0, on the source's surface) whose UVs are
/// 0.05 + scale (x, y) at its corners, mirrored in u about their centre when \p mirrored.
void add_mapped_triangle(uv::UVSurface& target, const std::array<Vec3, 3>& corners, double scale, bool mirrored) {
  const Index first = static_cast<Index>(target.points.size());
  std::array<Vec2, 3> uv;
  for (int k = 0; k < 3; ++k) {
    target.points.push_back(corners[k]);
    uv[k] = Vec2(0.05 + scale * corners[k].x(), 0.05 + scale * corners[k].y());
  }
  if (mirrored) {
    const double centre = (uv[0].x() + uv[1].x() + uv[2].x()) / 3.0;
    for (Vec2& x : uv) x.x() = 2 * centre - x.x();
  }
  target.triangles.push_back({first, first + 1, first + 2});
  target.uvs.push_back(uv);
  target.chart.push_back(0);
  target.created.push_back(0);
}

metrics::UVFidelityOptions sheet_figures() {
  metrics::UVFidelityOptions fo;
  fo.texture_width = fo.texture_height = 1024;
  fo.match_tolerance = 1e-3;
  return fo;
}

/// The report of converting \p mesh with \p o, every failure a test failure.
nlohmann::json convert_report(const Mesh& mesh, const pipeline::ConvertOptions& o) {
  const auto result = pipeline::convert(mesh, o);
  for (const auto& f : result.failures) ADD_FAILURE() << f;
  return result.report;
}

nlohmann::json convert_uv(const std::string& path, const std::string& mode) {
  pipeline::ConvertOptions o;
  o.uv_transfer = mode;
  return convert_report(io::read_mesh(path), o);
}

const nlohmann::json& transferred(const nlohmann::json& report) { return report["total"]["uv_fidelity"]["transferred"]; }

/// The share of broken faces (%) of a report that must be simulation ready, printed with the
/// refinement's record under \p label.
double ready_broken_percent(const nlohmann::json& report, const std::string& label) {
  EXPECT_TRUE(report["total"]["simulation_ready"].get<bool>());
  const double broken = transferred(report)["broken_faces_percent"].get<double>();
  std::printf("[ info     ] %s: %.3f%% broken, refinement %s\n", label.c_str(), broken,
              report["parts"][0]["uv"]["cut"]["refined_uv"].dump().c_str());
  return broken;
}

}  // namespace

TEST(SourceAtlas, CubeFacesAreSixChartsMeetingAtEightJunctions) {
  const Mesh cube = cube_with_six_charts();
  const uv::SourceAtlas atlas(cube, {});
  EXPECT_EQ(atlas.num_islands(), 6u);
  EXPECT_EQ(atlas.num_charts(), 6u);
  EXPECT_EQ(atlas.seam_edges(), 12u);
  EXPECT_EQ(atlas.slit_edges(), 0u);
  EXPECT_EQ(atlas.num_junctions(), 8u);
  // A point just off the middle of the face x = 1 lands on that face's chart with its UV.
  const uv::Host h = atlas.locate(Vec3(1.01, 0.5, 0.5), Vec3(1, 0, 0));
  ASSERT_TRUE(h.found());
  EXPECT_NEAR(h.distance, 0.01, 1e-12);
  const Vec2 u = atlas.uv_at(h);
  EXPECT_NEAR(u.x(), 5 / 6.0 + 0.075, 1e-9);
  EXPECT_NEAR(u.y(), 0.075, 1e-9);
  // Restricted to another chart, the closest point of that chart (on the shared edge or beyond).
  const uv::Host other = atlas.locate(Vec3(1.01, 0.5, 0.5), Vec3(1, 0, 0), atlas.chart(atlas.locate(Vec3(0.5, 0.5, -0.01)).triangle));
  EXPECT_GT(other.distance, 0.5);
}

TEST(SourceAtlas, BendCutsSplitABandWrappedAroundACubeAtItsCreases) {
  const Mesh cube = cube_with_a_wrapped_band();
  const uv::SourceAtlas plain(cube, {});
  EXPECT_EQ(plain.num_islands(), 3u);
  EXPECT_EQ(plain.slit_edges(), 1u);  // the band's seam, inside its island
  EXPECT_EQ(plain.num_charts(), 4u);  // the band split in two so that the seam's sides part
  EXPECT_EQ(plain.bend_edges(), 0u);
  // Across each of the band's three creases its map changes by 256 texels per unit at 1024^2,
  // so a rounding of 0.1 in radius over the right angle misses it by 256 * 0.1 * (pi/2) / 2 =
  // 20 texels: cut at 4, not at 25; the flat diagonals of the sides never.
  uv::BendCuts bends;
  bends.min_texels = 4;
  bends.voxel = 0.1;
  const uv::SourceAtlas cut(cube, {}, bends);
  EXPECT_EQ(cut.bend_edges(), 3u);
  EXPECT_EQ(cut.num_islands(), 3u);
  EXPECT_EQ(cut.num_charts(), 6u);  // the band's four sides, the two caps
  EXPECT_EQ(cut.seam_edges(), plain.seam_edges());
  EXPECT_EQ(cut.slit_edges(), 1u);
  bends.min_texels = 25;
  const uv::SourceAtlas uncut(cube, {}, bends);
  EXPECT_EQ(uncut.bend_edges(), 0u);
  EXPECT_EQ(uncut.num_charts(), 4u);
}

TEST(SourceAtlas, AFoldOfTheMapIsCutSoThatNoTriangleReachesOverBothSides) {
  // A target triangle over the midline of the mirrored sheet has corners whose u grows away
  // from it on both sides: its linear UVs miss the midline's by up to 0.025 (26 texels of 1024).
  // The map's rate away from the midline is 256 texels per unit into either half, a kink of 512:
  // a triangle of edge 0.2 straddling it misses by 512 * 0.2 / 4 = 26 texels.
  const Mesh sheet = sheet_with_a_mirrored_texture();
  const uv::SourceAtlas plain(sheet, {});
  EXPECT_EQ(plain.kink_edges(), 0u);
  EXPECT_EQ(plain.num_charts(), 1u);
  uv::BendCuts bends;
  bends.kink_texels = 25;
  bends.edge_length = 0.2;
  bends.min_length = 0.4;
  const uv::SourceAtlas cut(sheet, {}, bends);
  EXPECT_EQ(cut.kink_edges(), 10u);  // the midline's edges, no other
  EXPECT_EQ(cut.bend_edges(), 0u);
  EXPECT_EQ(cut.slit_edges(), 0u);
  EXPECT_EQ(cut.num_islands(), 1u);
  EXPECT_EQ(cut.num_charts(), 2u);  // the two halves
  bends.kink_texels = 27;  // over the kink
  EXPECT_EQ(uv::SourceAtlas(sheet, {}, bends).kink_edges(), 0u);
  bends.kink_texels = 25;
  bends.min_length = 1.5;  // longer than the midline
  EXPECT_EQ(uv::SourceAtlas(sheet, {}, bends).kink_edges(), 0u);

  const auto [points, triangles] = flat_target(plain, -0.9, 9);  // no vertex on x = 0
  const metrics::UVFidelityOptions fo = sheet_figures();
  uv::TransferOptions o;
  o.created_distance = 2;
  o.min_edge_length = 1e-3;
  const metrics::UVFidelity before = metrics::measure_uv_fidelity(plain, uv::cut_along_seams(plain, points, triangles, o), fo);
  EXPECT_GE(before.transferred.broken_faces, 8u);
  EXPECT_GT(before.transferred.max, 12.0);

  const uv::UVSurface s = uv::cut_along_seams(cut, points, triangles, o);
  const metrics::UVFidelity after = metrics::measure_uv_fidelity(cut, s, fo);
  EXPECT_EQ(after.transferred.broken_faces, 0u);
  EXPECT_LT(after.transferred.max, 0.5);
  EXPECT_EQ(after.transferred.flipped_faces, 0u);
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    double lo = 1, hi = -1;
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = s.points[s.triangles[t][k]];
      lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
      // The fold is no seam: both sides give the midline the same UV.
      if (std::abs(p.x()) < 1e-9) {
        EXPECT_NEAR(s.uvs[t][k].x(), 0.25, 1e-9);
      }
    }
    EXPECT_FALSE(lo < -1e-3 && hi > 1e-3) << "a triangle from x = " << lo << " to " << hi;
  }
}

TEST(SourceAtlas, LocateInAChartOfOneTriangleFindsThatTriangle) {
  // Two sheets 0.01 apart facing away from each other (z = 0 up, z = -0.01 down), 4 x 4 quads
  // each, every triangle its own chart (sofa_teeth's layout): restricted to a chart, the host is
  // that chart's triangle at its closest point, whether it faces the query's normal or not.
  Mesh m;
  m.part_names = {"sheets"};
  for (int sheet = 0; sheet < 2; ++sheet) {
    const Index base = static_cast<Index>(m.points.size());
    for (int j = 0; j <= 4; ++j)
      for (int i = 0; i <= 4; ++i) m.points.emplace_back(0.25 * i, 0.25 * j, sheet ? -0.01 : 0.0);
    for (Index j = 0; j < 4; ++j)
      for (Index i = 0; i < 4; ++i) {
        const Index a = base + j * 5 + i, b = a + 1, c = a + 6, d = a + 5;
        for (const std::array<Index, 3>& t : {std::array<Index, 3>{a, b, c}, std::array<Index, 3>{a, c, d}}) {
          Index tri[3] = {t[0], t[1], t[2]};
          if (sheet) std::swap(tri[1], tri[2]);
          Index uv[3];
          const double u0 = 0.01 * static_cast<double>(m.uvs.size() / 3);
          for (int k = 0; k < 3; ++k) {
            uv[k] = static_cast<Index>(m.uvs.size());
            m.uvs.emplace_back(u0 + (k == 1 ? 0.005 : 0.0), k == 2 ? 0.005 : 0.0);
          }
          m.add_face(tri, uv, 3, 0, kNone);
        }
      }
  }
  const uv::SourceAtlas atlas(m, {});
  ASSERT_EQ(atlas.num_charts(), atlas.size());
  for (const Vec3& x : {Vec3(0.3, 0.6, 0.004), Vec3(0.9, 0.1, -0.004), Vec3(-0.2, 1.3, 0.5)})
    for (const Vec3& n : {Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(0, 0, 0)})
      for (Index f = 0; f < atlas.size(); ++f) {
        const uv::Host h = atlas.locate(x, n, atlas.chart(f));
        ASSERT_EQ(h.triangle, f);
        const Triangle& t = atlas.triangles()[f];
        const auto& q = atlas.points();
        const Vec3 p = closest_point_on_triangle(x, q[t[0]], q[t[1]], q[t[2]]);
        EXPECT_NEAR((h.point - p).norm(), 0.0, 1e-12);
        EXPECT_NEAR(h.distance, (p - x).norm(), 1e-12);
      }
}

TEST(SourceAtlas, LocateInAChartPrefersItsClosestHostToAFartherPartFacingTheQuery) {
  // One chart folded into a U: a strip of unit quads along x at z = 0, a wall at x = 4, and the
  // strip back at z = -1, facing the other way. A point 0.2 over the top strip whose surface
  // faces away from it (a surface stage 1 turned back) lies on the top strip's part of the map:
  // the bottom strip 1.2 away faces its way, but the facing only tells apart hosts within half
  // an edge of the closest (sofa_head's ear took UVs 2.3 units off, 90 texels wrong, that way).
  Mesh m;
  m.part_names = {"u"};
  const std::array<std::array<double, 2>, 10> path = {{{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {4, -1}, {3, -1}, {2, -1}, {1, -1}, {0, -1}}};
  for (std::size_t k = 0; k < path.size(); ++k)
    for (int y = 0; y <= 1; ++y) {
      m.points.emplace_back(path[k][0], y, path[k][1]);
      m.uvs.emplace_back(0.1 * static_cast<double>(k), 0.5 * y);
    }
  for (Index k = 0; k + 1 < path.size(); ++k) {
    const Index a = 2 * k, b = 2 * k + 2, c = 2 * k + 3, d = 2 * k + 1;
    for (const std::array<Index, 3>& t : {std::array<Index, 3>{a, b, c}, std::array<Index, 3>{a, c, d}}) {
      const Index tri[3] = {t[0], t[1], t[2]};
      m.add_face(tri, tri, 3, 0, kNone);
    }
  }
  const uv::SourceAtlas atlas(m, {});
  ASSERT_EQ(atlas.num_charts(), 1u);
  const Vec3 x(0.5, 0.5, 0.2);
  const uv::Host top = atlas.locate(x);
  ASSERT_TRUE(top.found());
  EXPECT_NEAR(top.distance, 0.2, 1e-12);
  const Vec3 turned = -atlas.normal(top.triangle);  // faces the bottom strip's way
  for (const Index chart : {kNone, atlas.chart(top.triangle)}) {
    const uv::Host h = atlas.locate(x, turned, chart);
    ASSERT_TRUE(h.found());
    EXPECT_NEAR(h.point.z(), 0.0, 1e-12) << "chart " << chart;
    EXPECT_NEAR(h.distance, 0.2, 1e-12) << "chart " << chart;
    EXPECT_NEAR((atlas.uv_at(h) - Vec2(0.05, 0.25)).norm(), 0.0, 1e-12) << "chart " << chart;
  }
  // Between the strips, facing the bottom strip's way: the bottom strip 0.6 away is within reach
  // of the top strip 0.4 away, and is taken (the two sides of a thin sheet told apart).
  const Vec3 between(0.5, 0.5, -0.4);
  const uv::Host h = atlas.locate(between, atlas.normal(atlas.locate(Vec3(0.5, 0.5, -1.2)).triangle), atlas.chart(top.triangle));
  EXPECT_NEAR(h.point.z(), -1.0, 1e-12);
}

TEST(SourceAtlas, FoldedTrianglesTurnAgainstTheirChartAndAMirroredChartIsNotFolded) {
  // A 2x2-quad square whose middle point's UV is pulled past the right border: the triangles
  // between it and the right column turn over; the chart's outline (its total area) does not.
  for (const bool mirrored : {false, true}) {
    Mesh m;
    m.part_names = {"square"};
    for (int y = 0; y <= 2; ++y)
      for (int x = 0; x <= 2; ++x) {
        m.points.emplace_back(x, y, 0);
        const double u = (x == 1 && y == 1) ? 1.4 : x / 2.0;
        m.uvs.emplace_back(mirrored ? 1 - u : u, y / 2.0);
      }
    for (Index y = 0; y < 2; ++y)
      for (Index x = 0; x < 2; ++x) {
        const Index q[4] = {3 * y + x, 3 * y + x + 1, 3 * (y + 1) + x + 1, 3 * (y + 1) + x};
        m.add_face(q, q, 4, 0, kNone);
      }
    const uv::SourceAtlas atlas(triangulate(m), {});
    ASSERT_EQ(atlas.num_charts(), 1u);
    std::size_t folded = 0;
    for (Index t = 0; t < atlas.size(); ++t) {
      const bool against = mirrored ? atlas.uv_area2(t) > 0 : atlas.uv_area2(t) < 0;
      EXPECT_EQ(atlas.folded(t), against) << t;
      folded += atlas.folded(t);
    }
    EXPECT_GT(folded, 0u);
    EXPECT_LT(folded, atlas.size() / 2);
  }
}

TEST(SourceAtlas, ModesParseAndBadModesAreInputErrors) {
  EXPECT_EQ(uv::parse_transfer_mode("cut"), uv::TransferMode::cut);
  EXPECT_EQ(uv::parse_transfer_mode("island"), uv::TransferMode::island);
  EXPECT_EQ(uv::parse_transfer_mode("nearest"), uv::TransferMode::nearest);
  EXPECT_EQ(uv::parse_transfer_mode("none"), uv::TransferMode::none);
  EXPECT_THROW(uv::parse_transfer_mode("blender"), InputError);
}

TEST(SourceAtlas, CutSplitsEveryTriangleThatStraddlesACubeEdge) {
  // A coarse box slightly larger than the cube, with diagonals across the cube's edges: after
  // the cut every triangle's corners share a chart, and each corner's UV is its chart's.
  const Mesh cube = cube_with_six_charts();
  const uv::SourceAtlas atlas(cube, {});
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
  // An octahedron around the cube's centre: every face straddles three cube faces.
  for (const Vec3& d : {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1)})
    points.push_back(Vec3(0.5, 0.5, 0.5) + 0.8 * d);
  triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  uv::TransferOptions o;
  o.created_distance = 0.5;
  o.min_edge_length = 1e-3;
  const uv::UVSurface cut = uv::cut_along_seams(atlas, points, triangles, o);
  EXPECT_GT(cut.triangles.size(), triangles.size());
  EXPECT_GT(cut.seam_edges.size(), 0u);
  // Every corner of every cut triangle lies on the triangle's chart: its closest point in that
  // chart is as close as its closest point anywhere (on the chart, or on its border seam).
  for (std::size_t t = 0; t < cut.triangles.size(); ++t) {
    ASSERT_TRUE(cut.has_uv(t));
    for (int k = 0; k < 3; ++k) {
      const Vec3& x = cut.points[cut.triangles[t][k]];
      const uv::Host in_chart = atlas.locate(x, Vec3::Zero(), cut.chart[t]);
      EXPECT_NEAR(in_chart.distance, atlas.locate(x).distance, 1e-6) << "triangle " << t << " corner " << k;
      EXPECT_NEAR((cut.uvs[t][k] - atlas.uv_at(in_chart)).norm(), 0.0, 1e-9);
    }
  }
  // Nearest, on the same target, keeps the octahedron's triangles, whose corners lie on different
  // charts: its triangles interpolate across the cube's edges.
  const uv::UVSurface nearest = uv::transfer_nearest(atlas, points, triangles, o);
  ASSERT_EQ(nearest.triangles.size(), triangles.size());
  for (const Triangle& t : nearest.triangles) {
    const Index c0 = atlas.chart(atlas.locate(nearest.points[t[0]]).triangle);
    bool straddles = false;
    for (int k = 1; k < 3; ++k) straddles = straddles || atlas.chart(atlas.locate(nearest.points[t[k]]).triangle) != c0;
    EXPECT_TRUE(straddles);
  }
}

TEST(SourceAtlas, CutKeepsThePointsItMayNotMove) {
  // The octahedron around the six-chart cube, cut with every point frozen: the octahedron's own
  // points stay where they are and every new point lies on one of its triangles, so the cut
  // surface is the octahedron subdivided in its own planes. A seam that passes near a frozen
  // point runs through the point instead, so a corner lies off its triangle's chart by at most
  // the snap ratio of an edge. The cut without frozen points, on the same target, moves points.
  const Mesh cube = cube_with_six_charts();
  const uv::SourceAtlas atlas(cube, {});
  std::vector<Vec3> points;
  for (const Vec3& d : {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1)})
    points.push_back(Vec3(0.5, 0.5, 0.5) + 0.8 * d);
  points[0] = Vec3(1.3, 1.22, 0.55);  // near the plane x = y: crossings of the seam there come near it
  const std::vector<Triangle> triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                           {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  uv::TransferOptions o;
  o.created_distance = 0.5;
  o.min_edge_length = 1e-3;
  o.snap_ratio = 0.3;
  auto off_octahedron = [&](const Vec3& x) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const Triangle& t : triangles)
      nearest = std::min(nearest, (closest_point_on_triangle(x, points[t[0]], points[t[1]], points[t[2]]) - x).norm());
    return nearest;
  };
  // Triangles whose centroid left the octahedron: bent by a point moved along an edge.
  auto bent_triangles = [&](const uv::UVSurface& c) {
    std::size_t bent = 0;
    for (const Triangle& t : c.triangles) bent += off_octahedron((c.points[t[0]] + c.points[t[1]] + c.points[t[2]]) / 3) > 1e-12;
    return bent;
  };
  const uv::UVSurface free = uv::cut_along_seams(atlas, points, triangles, o);
  EXPECT_GT(free.snapped_vertices, 0u);
  EXPECT_GT(bent_triangles(free), 0u);
  o.keep_positions_at = [](const Vec3&) { return true; };
  const uv::UVSurface cut = uv::cut_along_seams(atlas, points, triangles, o);
  EXPECT_GT(cut.split_edges, 0u);
  EXPECT_GT(cut.seam_edges.size(), 0u);
  ASSERT_GE(cut.points.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) EXPECT_EQ(cut.points[i], points[i]) << "point " << i;
  for (const Vec3& x : cut.points) EXPECT_LT(off_octahedron(x), 1e-12);
  EXPECT_EQ(bent_triangles(cut), 0u);
  const double edge = (points[0] - points[2]).norm();
  double off = 0;
  for (std::size_t t = 0; t < cut.triangles.size(); ++t) {
    ASSERT_TRUE(cut.has_uv(t));
    for (int k = 0; k < 3; ++k) {
      const Vec3& x = cut.points[cut.triangles[t][k]];
      const uv::Host in_chart = atlas.locate(x, Vec3::Zero(), cut.chart[t]);
      off = std::max(off, in_chart.distance - atlas.locate(x).distance);
      EXPECT_NEAR((cut.uvs[t][k] - atlas.uv_at(in_chart)).norm(), 0.0, 1e-9);
    }
  }
  EXPECT_LE(off, o.snap_ratio * edge);
}

TEST(SourceAtlas, CutFindsAChartInsideATriangleWhoseCornersShareAnother) {
  // A unit square in z = 0 as a 10 x 10 grid of quads, chart A, except the nine quads of
  // [0.6, 0.9] x [0.1, 0.4], their own island B elsewhere in the atlas. The target: two triangles
  // over the square. Every corner and every edge midpoint of the target lies in A; B lies inside
  // the triangle (0,0) (1,0) (1,1), around its centroid, touching none of its edges.
  Mesh m;
  m.part_names = {"square"};
  for (int j = 0; j <= 10; ++j)
    for (int i = 0; i <= 10; ++i) m.points.emplace_back(0.1 * i, 0.1 * j, 0.0);
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i) {
      const Index q[4] = {Index(11 * j + i), Index(11 * j + i + 1), Index(11 * (j + 1) + i + 1), Index(11 * (j + 1) + i)};
      const bool island = j >= 1 && j <= 3 && i >= 6 && i <= 8;
      Index uv[4];
      for (int k = 0; k < 4; ++k) {
        const Vec3& x = m.points[q[k]];
        uv[k] = static_cast<Index>(m.uvs.size());
        m.uvs.emplace_back(island ? Vec2(0.5 * x[0] + 0.5, 0.5 * x[1] + 0.5) : Vec2(0.4 * x[0], 0.4 * x[1]));
      }
      m.add_face(q, uv, 4, 0, kNone);
    }
  const uv::SourceAtlas atlas(triangulate(m), {});
  const std::vector<Vec3> points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const std::vector<Triangle> triangles = {{0, 1, 2}, {0, 2, 3}};
  uv::TransferOptions o;
  o.created_distance = 0.5;
  o.min_edge_length = 1e-3;
  const uv::UVSurface cut = uv::cut_along_seams(atlas, points, triangles, o);
  // B is found and carried by triangles of its own, most of its area (without the probes of
  // the cut, none: the two triangles stay whole, in A). Known limit: where B's border turns
  // inside a target triangle (its four corners) that triangle cuts the corner off.
  const Index chart_b = atlas.chart(atlas.locate(Vec3(0.75, 0.25, 0)).triangle);
  ASSERT_NE(chart_b, atlas.chart(atlas.locate(Vec3(0.2, 0.5, 0)).triangle));
  double area_b = 0;
  for (std::size_t t = 0; t < cut.triangles.size(); ++t)
    if (cut.chart[t] == chart_b) {
      const Triangle& tri = cut.triangles[t];
      area_b += 0.5 * (cut.points[tri[1]] - cut.points[tri[0]]).cross(cut.points[tri[2]] - cut.points[tri[0]]).norm();
    }
  EXPECT_GT(area_b, 0.75 * 0.09);
  EXPECT_LT(area_b, 1.1 * 0.09);
  const metrics::UVFidelityOptions fo = sheet_figures();
  const metrics::UVFidelity f = metrics::measure_uv_fidelity(atlas, cut, fo);
  EXPECT_GT(f.transferred.faces, 8u);
  EXPECT_LE(f.transferred.broken_faces, 4u);
  EXPECT_LT(f.transferred.p95, 0.5);
}

TEST(SourceAtlas, CutSeparatesTheSidesOfAGapInsideOneChart) {
  // One chart: a sheet in z = 0 over x in [-1, 1], y in [0, 1] with a groove along y (width
  // 0.01, depth 0.3), its UVs the arc length across the profile. A flat target over the groove,
  // as stage 1 leaves a gap narrower than its voxels: its points left of x = 0 project onto the
  // groove's left rim, those right of it onto the right rim, 0.21 apart in UV (215 texels) although both
  // rims lie in one chart. The cut must split the target there; without it, the triangles over
  // the groove interpolate across it.
  const double e = 0.005, depth = 0.3;
  const std::vector<Vec2> profile = {{-1, 0}, {-e, 0}, {-e, -depth}, {e, -depth}, {e, 0}, {1, 0}};
  const std::vector<int> pieces = {10, 3, 1, 3, 10};
  std::vector<Vec2> across;  // (x, z) points of the profile
  std::vector<double> arc;
  double length = 0;
  across.push_back(profile[0]);
  arc.push_back(0);
  for (std::size_t k = 0; k + 1 < profile.size(); ++k)
    for (int i = 1; i <= pieces[k]; ++i) {
      across.push_back(profile[k] + (profile[k + 1] - profile[k]) * (double(i) / pieces[k]));
      length += (profile[k + 1] - profile[k]).norm() / pieces[k];
      arc.push_back(length);
    }
  Mesh m;
  m.part_names = {"grooved sheet"};
  const int rows = 10, columns = static_cast<int>(across.size());
  for (int j = 0; j <= rows; ++j)
    for (int i = 0; i < columns; ++i) {
      m.points.emplace_back(across[i].x(), double(j) / rows, across[i].y());
      m.uvs.emplace_back(0.05 + 0.9 * arc[i] / length, 0.05 + 0.9 * double(j) / rows);
    }
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i + 1 < columns; ++i) {
      const Index q[4] = {Index(j * columns + i), Index(j * columns + i + 1), Index((j + 1) * columns + i + 1),
                          Index((j + 1) * columns + i)};
      m.add_face(q, q, 4, 0, kNone);
    }
  const uv::SourceAtlas atlas(triangulate(m), {});
  ASSERT_EQ(atlas.num_charts(), 1u);
  // The target: 9 x 4 quads over x in [-0.9, 0.9], y in [0.1, 0.9] (no vertex on x = 0).
  const auto [points, triangles] = flat_target(atlas, -0.9, 9);
  const metrics::UVFidelityOptions fo = sheet_figures();
  uv::TransferOptions o;
  o.created_distance = 0.5;
  o.min_edge_length = 1e-3;
  const uv::UVSurface whole = uv::cut_along_seams(atlas, points, triangles, o);
  EXPECT_EQ(whole.jump_cuts, 0u);
  EXPECT_GE(metrics::measure_uv_fidelity(atlas, whole, fo).transferred.broken_faces, 8u);  // the 8 over the groove

  o.jump = 2.0 / 1024;
  const uv::UVSurface cut = uv::cut_along_seams(atlas, points, triangles, o);
  EXPECT_GE(cut.jump_cuts, 4u);
  const metrics::UVFidelity f = metrics::measure_uv_fidelity(atlas, cut, fo);
  EXPECT_EQ(f.transferred.broken_faces, 0u);
  EXPECT_LT(f.transferred.max, 2.0);  // the rims' kinks inside the triangles beside the cut
  EXPECT_EQ(f.transferred.flipped_faces, 0u);
  // No triangle has corners on both sides, and the jump's edges are seams (hard edges for the
  // remesh): they run along x = 0 from y = 0.1 to 0.9.
  for (const Triangle& t : cut.triangles) {
    double lo = 1, hi = -1;
    for (Index v : t) lo = std::min(lo, cut.points[v].x()), hi = std::max(hi, cut.points[v].x());
    EXPECT_FALSE(lo < -1e-3 && hi > 1e-3) << "a triangle from x = " << lo << " to " << hi;
  }
  double seam_length = 0;
  for (const auto& [a, b] : cut.seam_edges) {
    EXPECT_NEAR(cut.points[a].x(), 0.0, 1e-3);
    EXPECT_NEAR(cut.points[b].x(), 0.0, 1e-3);
    seam_length += (cut.points[a] - cut.points[b]).norm();
  }
  EXPECT_NEAR(seam_length, 0.8, 1e-3);
}

TEST(SourceAtlas, CutSplitsTheTargetWhereTheMapBendsInsideOneChart) {
  // The roof's one chart, and a flat target z = -x / 2 through its ridge, tilted against it:
  // its points left of the ridge project onto the left face with u growing by 1/8 per unit of
  // x, those right of it onto the right face by 3/8. The map is continuous but bends at x = 0,
  // so a triangle over the ridge interpolates its corners' UVs wrongly inside (by 13 texels of
  // 1024 at an edge's middle). The cut must split the target along the bend.
  const uv::SourceAtlas atlas(roof_with_one_chart(), {});
  ASSERT_EQ(atlas.num_charts(), 1u);
  auto [points, triangles] = flat_target(atlas, -0.9, 9);  // no vertex on x = 0
  for (Vec3& p : points) p.z() = -0.5 * p.x();
  const metrics::UVFidelityOptions fo = sheet_figures();
  uv::TransferOptions o;
  o.created_distance = 2;
  o.min_edge_length = 1e-3;
  o.jump = 2.0 / 1024;
  const uv::UVSurface straight = uv::cut_along_seams(atlas, points, triangles, o);
  EXPECT_EQ(straight.kink_cuts, 0u);
  const metrics::UVFidelity before = metrics::measure_uv_fidelity(atlas, straight, fo);
  EXPECT_GE(before.transferred.broken_faces, 4u);
  EXPECT_GT(before.transferred.max, 8.0);

  o.kink = 1.0 / 1024;
  const uv::UVSurface cut = uv::cut_along_seams(atlas, points, triangles, o);
  EXPECT_GE(cut.kink_cuts, 4u);
  EXPECT_EQ(cut.jump_cuts, 0u);  // a bend, not a jump
  const metrics::UVFidelity f = metrics::measure_uv_fidelity(atlas, cut, fo);
  EXPECT_EQ(f.transferred.broken_faces, 0u);
  EXPECT_LT(f.transferred.max, 0.5);
  EXPECT_EQ(f.transferred.flipped_faces, 0u);
  for (const Triangle& t : cut.triangles) {
    double lo = 1, hi = -1;
    for (Index v : t) lo = std::min(lo, cut.points[v].x()), hi = std::max(hi, cut.points[v].x());
    EXPECT_FALSE(lo < -1e-3 && hi > 1e-3) << "a triangle from x = " << lo << " to " << hi;
  }
  // The bend is no seam: the UVs stay continuous across it.
  EXPECT_TRUE(cut.seam_edges.empty());
}

TEST(SourceAtlas, CutBringsAChordOfABendingSeamBackOntoIt) {
  // A flat sheet in z = 0 over x in [-1, 1], y in [0, 1], two charts either side of a seam bent
  // into a V: from (0, 0) to (0.45, 0.5) to (0, 1). An edge of the target between points on the
  // two arms runs inside the left chart, up to 0.225 from the right one: the right chart's
  // triangle along it would reach over the left chart's surface with the right chart's UVs.
  Mesh m;
  m.part_names = {"bent seam"};
  const std::vector<Vec3> p = {{-1, 0, 0}, {0, 0, 0}, {0.45, 0.5, 0}, {0, 1, 0}, {-1, 1, 0}, {1, 0, 0}, {1, 1, 0}};
  m.points = p;
  for (const Vec3& x : p) m.uvs.emplace_back(0.05 + 0.2 * (x.x() + 1), 0.05 + 0.4 * x.y());  // left chart
  for (const Vec3& x : p) m.uvs.emplace_back(0.55 + 0.2 * x.x(), 0.05 + 0.4 * x.y());        // right chart
  const Index n = static_cast<Index>(p.size());
  for (const std::array<Index, 3>& t : {std::array<Index, 3>{0, 1, 2}, {0, 2, 4}, {4, 2, 3}}) m.add_face(t.data(), t.data(), 3, 0, kNone);
  for (const std::array<Index, 3>& t : {std::array<Index, 3>{1, 5, 2}, {5, 6, 2}, {6, 3, 2}}) {
    const Index uv[3] = {t[0] + n, t[1] + n, t[2] + n};
    m.add_face(t.data(), uv, 3, 0, kNone);
  }
  const uv::SourceAtlas atlas(triangulate(m), {});
  ASSERT_EQ(atlas.num_charts(), 2u);
  // The target: two quads either side of the chord from (0.225, 0.25) to (0.225, 0.75), whose
  // ends lie on the seam's two arms.
  const std::vector<Vec3> points = {{-0.5, 0.25, 0}, {0.225, 0.25, 0}, {0.225, 0.75, 0}, {-0.5, 0.75, 0}, {0.9, 0.25, 0}, {0.9, 0.75, 0}};
  const std::vector<Triangle> triangles = {{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {1, 5, 2}};
  uv::TransferOptions o;
  o.created_distance = 0.5;
  o.min_edge_length = 1e-3;
  // How far the middle of the farthest seam edge lies from the chart it does not lie in.
  auto worst_sag = [&](const uv::UVSurface& s) {
    double worst = 0;
    for (const auto& [a, b] : s.seam_edges) {
      const Vec3 mid = 0.5 * (s.points[a] + s.points[b]);
      for (Index c = 0; c < 2; ++c) worst = std::max(worst, (atlas.locate(mid, Vec3::Zero(), c).point - mid).norm());
    }
    return worst;
  };
  const uv::UVSurface chords = uv::cut_along_seams(atlas, points, triangles, o);
  EXPECT_GT(worst_sag(chords), 0.02);
  o.seam_chord = 0.005;
  const uv::UVSurface cut = uv::cut_along_seams(atlas, points, triangles, o);
  // Split at its middle, the chord's halves snap onto the two arms; what is left of it near the
  // bend (0.006 measured) is a fortieth of the sag.
  EXPECT_LT(worst_sag(cut), 0.01);
  EXPECT_GT(cut.split_edges, chords.split_edges);
}

TEST(SourceAtlas, CutSplitsAnEdgeFromASeamOverAStripBorderedByOneChartOnBothSides) {
  // A sheet in z = 0 over x in [-1, 1], y in [0, 1.5]. Chart S: the strip x in [-0.07, -0.01],
  // y < 1, its own island. Chart A: all the rest, one U-shaped island whose map puts the strip's
  // left border at u = 0.40 and its right border at u = 0.60 (the top, y > 1, stretches between
  // them). A target vertex on the left seam is labelled {A, S}; the target edge from it to the
  // right, over the strip, has A at both ends and at its middle, yet A's map jumps across the
  // strip by 0.2 (205 texels). Unless the cut tests that edge for a jump too, the triangles on it
  // interpolate between A's two legs (the sofa raptor's midline, 28 texels).
  const std::vector<double> xs = [] {
    std::vector<double> x;
    for (int i = 0; i <= 10; ++i) x.push_back(-1 + 0.093 * i);   // to -0.07
    for (int i = 0; i <= 10; ++i) x.push_back(-0.01 + 0.101 * i);  // from -0.01
    return x;
  }();
  const std::vector<double> ys = {0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1, 1.1, 1.2, 1.3, 1.4, 1.5};
  auto u_of_a = [](double x) {
    return x <= -0.07 ? 0.05 + 0.35 * (x + 1) / 0.93 : x >= -0.01 ? 0.6 + 0.35 * (x + 0.01) / 1.01 : 0.4 + 0.2 * (x + 0.07) / 0.06;
  };
  Mesh m;
  m.part_names = {"sheet with a strip"};
  const Index columns = static_cast<Index>(xs.size());
  for (double y : ys)
    for (double x : xs) {
      m.points.emplace_back(x, y, 0);
      m.uvs.emplace_back(u_of_a(x), 0.05 + 0.4 * y);
    }
  for (Index j = 0; j + 1 < ys.size(); ++j)
    for (Index i = 0; i + 1 < columns; ++i) {
      const Index q[4] = {j * columns + i, j * columns + i + 1, (j + 1) * columns + i + 1, (j + 1) * columns + i};
      Index uv[4] = {q[0], q[1], q[2], q[3]};
      if (i == 10 && ys[j] < 1)  // the strip: its own UVs
        for (int k = 0; k < 4; ++k) {
          uv[k] = static_cast<Index>(m.uvs.size());
          m.uvs.emplace_back(0.45 + 0.1 * (m.points[q[k]].x() + 0.07) / 0.06, 0.7 + 0.25 * m.points[q[k]].y());
        }
      m.add_face(q, uv, 4, 0, kNone);
    }
  const uv::SourceAtlas atlas(triangulate(m), {});
  ASSERT_EQ(atlas.num_charts(), 2u);
  // The target: 8 x 4 quads over x in [-0.87, 0.73], y in [0.1, 0.9], a column of vertices on
  // the left seam (x = -0.07): the edges from it to the right leave the strip at 0.3 of their
  // length (nearer, a split would leave a sliver; the snap ratio is 0.2).
  const auto [points, triangles] = flat_target(atlas, -0.87, 8);
  const metrics::UVFidelityOptions fo = sheet_figures();
  uv::TransferOptions o;
  o.created_distance = 0.5;
  o.min_edge_length = 1e-3;
  o.jump = 2.0 / 1024;
  const uv::UVSurface blind = uv::cut_along_seams(atlas, points, triangles, o);
  const metrics::UVFidelity smeared = metrics::measure_uv_fidelity(atlas, blind, fo);
  EXPECT_GE(smeared.transferred.broken_faces, 1u);
  EXPECT_GT(smeared.transferred.max, 100.0);

  o.seam_end_jump = 16.0 / 1024;
  const uv::UVSurface cut = uv::cut_along_seams(atlas, points, triangles, o);
  const metrics::UVFidelity f = metrics::measure_uv_fidelity(atlas, cut, fo);
  EXPECT_EQ(f.transferred.broken_faces, 0u);
  EXPECT_LT(f.transferred.max, 2.0);
  EXPECT_EQ(f.transferred.flipped_faces, 0u);
  // The strip under the target (0.06 x 0.8) is carried by triangles of S, the rest by A's.
  const Index chart_s = atlas.chart(atlas.locate(Vec3(-0.04, 0.5, 0)).triangle);
  double area_s = 0;
  for (std::size_t t = 0; t < cut.triangles.size(); ++t) {
    const Triangle& tri = cut.triangles[t];
    const double area = 0.5 * (cut.points[tri[1]] - cut.points[tri[0]]).cross(cut.points[tri[2]] - cut.points[tri[0]]).norm();
    const double x = (cut.points[tri[0]].x() + cut.points[tri[1]].x() + cut.points[tri[2]].x()) / 3;
    if (cut.chart[t] == chart_s) {
      area_s += area;
      EXPECT_TRUE(x > -0.07 && x < -0.01) << "a triangle of S at x = " << x;
    }
  }
  EXPECT_NEAR(area_s, 0.048, 1e-4);
}

TEST(SourceAtlas, SurfaceOverAClosedGapOrFarFromTheSourceIsCreated) {
  // Two parallel cylinders (radius 0.5, axes along y at x = +-0.51): a gap 0.02 wide between
  // them, narrower than a voxel, which stage 1 closes by a bridge. The bridge's closest source is
  // the cylinders' walls, facing sideways: it lies on no source surface. Points on a cylinder are
  // the source's, also where the output's normal turns up to 65 degrees from it (stage 1 rounding
  // a crease) or faces the cylinder's front from behind (the back of a sheet); far points are caps.
  Mesh m;
  m.part_names = {"two cylinders"};
  const double pi = 3.14159265358979323846, radius = 0.5, axis = 0.51;
  const int around = 96, rows = 4;
  for (double side : {-1.0, 1.0}) {
    const Index first_point = static_cast<Index>(m.points.size()), first_uv = static_cast<Index>(m.uvs.size());
    for (int j = 0; j <= rows; ++j)
      for (int i = 0; i <= around; ++i) {
        const double a = 2 * pi * i / around;
        if (i < around) m.points.emplace_back(side * axis + radius * std::cos(a), double(j) / rows, radius * std::sin(a));
        m.uvs.emplace_back((side < 0 ? 0.0 : 0.5) + 0.45 * i / around, 0.9 * j / rows);
      }
    for (int j = 0; j < rows; ++j)
      for (int i = 0; i < around; ++i) {
        auto point = [&](int ii, int jj) { return first_point + Index(jj * around + ii % around); };
        auto uv = [&](int ii, int jj) { return first_uv + Index(jj * (around + 1) + ii); };
        const Index q[4] = {point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)};
        const Index u[4] = {uv(i, j), uv(i + 1, j), uv(i + 1, j + 1), uv(i, j + 1)};
        m.add_face(q, u, 4, 0, kNone);
      }
  }
  const uv::SourceAtlas atlas(triangulate(m), {});
  const double created_distance = 0.2;
  const Vec3 up(0, 0, 1);
  // The bridge at the narrowest of the gap, and higher up where the walls turn towards it.
  EXPECT_TRUE(uv::on_created_surface(atlas, Vec3(0, 0.5, 0.05), up, created_distance));
  EXPECT_TRUE(uv::on_created_surface(atlas, Vec3(0, 0.5, 0.1), up, created_distance));
  // On top of a cylinder, and on its side facing the gap.
  EXPECT_FALSE(uv::on_created_surface(atlas, Vec3(axis, 0.5, radius), up, created_distance));
  EXPECT_FALSE(uv::on_created_surface(atlas, Vec3(-axis, 0.5, radius), up, created_distance));
  EXPECT_FALSE(uv::on_created_surface(atlas, Vec3(axis - radius, 0.5, 0), Vec3(-1, 0, 0), created_distance));
  // Turned from the cylinder's normal (here +z) by 65 degrees: the source's; by 80: not.
  auto turned = [&](double degrees) { return Vec3(std::sin(degrees * pi / 180), 0, std::cos(degrees * pi / 180)); };
  EXPECT_FALSE(uv::on_created_surface(atlas, Vec3(axis, 0.5, radius), turned(65), created_distance));
  EXPECT_TRUE(uv::on_created_surface(atlas, Vec3(axis, 0.5, radius), turned(80), created_distance));
  EXPECT_TRUE(uv::on_created_surface(atlas, Vec3(axis, 0.5, radius), turned(120), created_distance));
  // Facing the cylinder's front from behind, as the back of a sheet's shell does: the source's.
  EXPECT_FALSE(uv::on_created_surface(atlas, Vec3(axis, 0.5, radius + 0.01), -up, created_distance));
  // Far from the source (a cap), and a degenerate triangle on the source (no facing to judge).
  EXPECT_TRUE(uv::on_created_surface(atlas, Vec3(axis, 0.5, radius + 0.3), up, created_distance));
  EXPECT_FALSE(uv::on_created_surface(atlas, Vec3(axis, 0.5, radius), Vec3::Zero(), created_distance));

  // flag_created on whole surfaces. A bridge strip over the gap: every face created. A step on
  // top of a cylinder, as an unremeshed isosurface makes (two flat treads and a vertical riser):
  // the riser faces sideways, but the surface around it faces up, so it is the source's.
  uv::UVSurface bridge;
  for (int j = 0; j <= 4; ++j)
    for (int i = 0; i <= 4; ++i) bridge.points.emplace_back(-0.02 + 0.01 * i, 0.3 + 0.1 * j, 0.05);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const Index a = Index(j * 5 + i);
      bridge.triangles.push_back({a, a + 1, a + 6});
      bridge.triangles.push_back({a, a + 6, a + 5});
    }
  uv::flag_created(atlas, bridge, created_distance);
  ASSERT_EQ(bridge.created.size(), bridge.triangles.size());
  for (char c : bridge.created) EXPECT_EQ(c, uv::kCreatedTurned);
  uv::UVSurface step;
  const double x0 = axis - 0.03, x1 = axis, x2 = axis + 0.03, low = radius - 0.001, high = radius + 0.004;
  step.points = {{x0, 0.4, low}, {x1, 0.4, low}, {x1, 0.6, low}, {x0, 0.6, low},       // lower tread
                 {x1, 0.4, high}, {x2, 0.4, high}, {x2, 0.6, high}, {x1, 0.6, high}};  // upper tread
  step.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7},
                    {1, 4, 7}, {1, 7, 2}};  // the riser at x = axis, facing -x
  EXPECT_TRUE(uv::on_created_surface(atlas, Vec3(x1, 0.5, 0.5 * (low + high)), Vec3(-1, 0, 0), created_distance));
  uv::flag_created(atlas, step, created_distance);
  for (std::size_t t = 0; t < step.triangles.size(); ++t) EXPECT_EQ(step.created[t], 0) << "triangle " << t;
  // Lifted above the cylinder by more than created_distance: a cap.
  for (Vec3& p : step.points) p.z() += 0.3;
  uv::flag_created(atlas, step, created_distance);
  for (std::size_t t = 0; t < step.triangles.size(); ++t) EXPECT_EQ(step.created[t], uv::kCreatedFar) << "triangle " << t;
}

TEST(SourceAtlas, TheWallStageOneWrapsRoundARimOfTheSourceIsCreated) {
  // An open sheet z = 0 over [0, 1]^2, and the same sheet with a flap folded back over it at
  // x = 1 (turned by 170 degrees there) or bent up like a box's side (by 90: a crease, no rim).
  // Stage 1 gives the sheet a thickness and wraps its rims in rounded walls, whose faces turn
  // from the sheet by 60 to 90 degrees: surface the source does not have. Faces turned as much
  // away from any rim are the source's (stage 1 rounding a crease); so are faces turned less,
  // unless they lie past the rim (over a hole stage 1 capped).
  const double pi = 3.14159265358979323846;
  auto sheet = [&](double flap_degrees) {
    Mesh m;
    m.part_names = {"sheet"};
    const int n = 8;
    auto add_grid = [&](auto position) {
      const Index first = static_cast<Index>(m.points.size());
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
          m.points.push_back(position(double(i) / n, double(j) / n));
          m.uvs.emplace_back(0.05 + 0.9 * m.points.back().x() * 0.5 + (first ? 0.5 : 0.0), 0.05 + 0.9 * double(j) / n);
        }
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const Index a = first + Index(j * (n + 1) + i);
          const Index q[4] = {a, a + 1, a + Index(n + 2), a + Index(n + 1)};
          m.add_face(q, q, 4, 0, kNone);
        }
    };
    add_grid([](double x, double y) { return Vec3(x, y, 0); });
    if (flap_degrees > 0) {
      const double a = (180 - flap_degrees) * pi / 180;  // the flap runs back from x = 1 at this angle
      add_grid([&](double s, double y) { return Vec3(1 - (1 - s) * std::cos(a), y, (1 - s) * std::sin(a)); });
    }
    return uv::SourceAtlas(triangulate(m), {});
  };
  // Small triangles at a centroid, facing a way.
  auto faces = [](const std::vector<std::pair<Vec3, Vec3>>& at) {
    uv::UVSurface s;
    for (const auto& [c, normal] : at) {
      const Vec3 u = normal.unitOrthogonal() * 0.005, v = normal.cross(u);
      const Index k = static_cast<Index>(s.points.size());
      s.points.push_back(c + u);
      s.points.push_back(c + v - 0.5 * u);
      s.points.push_back(c - v - 0.5 * u);
      s.triangles.push_back({k, k + 1, k + 2});
    }
    return s;
  };
  const double created_distance = 0.05;  // rims reach twice as far
  // at_rim: by the rim, not wholly past it (see the cap below).
  const Vec3 at_rim(0.998, 0.5, 0.02), inside(0.5, 0.5, 0.02), near_rim(0.93, 0.5, 0.02), off_rim(0.85, 0.5, 0.02);
  // Turned towards +x from the way the sheet faces (the atlas orients it, up or down).
  Vec3 up;
  auto turned = [&](double degrees) { return Vec3(std::sin(degrees * pi / 180) * Vec3::UnitX() + std::cos(degrees * pi / 180) * up); };
  {
    const uv::SourceAtlas open = sheet(0);
    up = open.normal(open.locate(inside).triangle);
    uv::UVSurface s = faces({{at_rim, turned(65)}, {at_rim, turned(50)}, {near_rim, turned(65)}, {off_rim, turned(65)},
                             {inside, turned(65)}, {inside, turned(0)}});
    uv::flag_created(open, s, created_distance);
    EXPECT_EQ(s.created[0], uv::kCreatedRim);
    EXPECT_EQ(s.created[1], 0) << "turned under 60 degrees";
    EXPECT_EQ(s.created[2], uv::kCreatedRim);
    EXPECT_EQ(s.created[3], 0) << "farther than twice created_distance from the rim";
    EXPECT_EQ(s.created[4], 0) << "no rim near";
    EXPECT_EQ(s.created[5], 0);
    // The figures' other rule comes first: turned past 75 degrees, the face spans a gap.
    uv::UVSurface wall = faces({{at_rim, turned(85)}});
    uv::flag_created(open, wall, created_distance);
    EXPECT_EQ(wall.created[0], uv::kCreatedTurned);
    // The transfers do not judge turns, only distance.
    uv::flag_created(open, s, created_distance, false);
    for (char c : s.created) EXPECT_EQ(c, 0);
    // Past the rim along the sheet's plane, facing the way the sheet does (the cap stage 1 put
    // over a hole, the part of it within created_distance of the hole's rim), whatever the turn.
    // And wholly past it, every corner's closest point on the rim, however far off the plane (the
    // lip stage 1 rounds over the rim), but not a face across the rim with its centroid past it
    // by a hair and farther off the plane (a corner over the sheet).
    uv::UVSurface cap = faces({{Vec3(1.04, 0.5, 0.01), turned(0)}, {Vec3(1.02, 0.5, 0.01), turned(30)},
                               {Vec3(1.01, 0.5, 0.02), turned(0)}, {Vec3(0.99, 0.5, 0.001), turned(0)}});
    const Index across = static_cast<Index>(cap.points.size());
    for (const Vec3& x : {Vec3(0.98, 0.45, 0.02), Vec3(1.03, 0.5, 0.02), Vec3(1.0, 0.55, 0.02)}) cap.points.push_back(x);
    cap.triangles.push_back({across, across + 1, across + 2});
    if (up.z() < 0) std::swap(cap.triangles.back()[1], cap.triangles.back()[2]);
    uv::flag_created(open, cap, created_distance);
    EXPECT_EQ(cap.created[0], uv::kCreatedRim);
    EXPECT_EQ(cap.created[1], uv::kCreatedRim);
    EXPECT_EQ(cap.created[2], uv::kCreatedRim) << "wholly past the rim, though farther off the sheet's plane than past it";
    EXPECT_EQ(cap.created[3], 0) << "over the sheet";
    EXPECT_EQ(cap.created[4], 0) << "across the rim";
    uv::flag_created(open, cap, created_distance, false);
    for (char c : cap.created) EXPECT_EQ(c, 0) << "the transfers judge distance only";
  }
  {
    const uv::SourceAtlas folded = sheet(170);
    up = folded.normal(folded.locate(inside).triangle);
    uv::UVSurface s = faces({{Vec3(1.02, 0.5, 0.04), turned(65)}, {inside, turned(65)}});
    uv::flag_created(folded, s, created_distance);
    EXPECT_EQ(s.created[0], uv::kCreatedRim) << "over the fold";
    EXPECT_EQ(s.created[1], 0);
  }
  {
    const uv::SourceAtlas box = sheet(90);
    up = box.normal(box.locate(inside).triangle);
    uv::UVSurface s = faces({{Vec3(1.02, 0.5, -0.02), turned(65)}});
    uv::flag_created(box, s, created_distance);
    EXPECT_EQ(s.created[0], 0) << "a crease of 90 degrees is no rim";
  }
}

TEST(SourceAtlas, ATriangleAlongASeamTakesTheChartItsInsideLiesOn) {
  // The unit square as two charts, x < 0.5 mapped to u in [0.05, 0.3] and x > 0.5 to u in
  // [0.7, 0.95], so the seam x = 0.5 parts them by 400 texels at 1024^2. Around the seam points
  // A (0.5, 0.4) and B (0.5, 0.6) four target triangles: L on the left (chart 0), R and R2 on the
  // right (chart 1), and X = (A, C, B) with C = (0.55, 0.5) just across the seam, given chart 0
  // as a cut that misplaced it would: its inside shows the left chart's border over the right.
  Mesh m;
  m.part_names = {"sheet"};
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 3; ++i) m.points.emplace_back(0.5 * i, j, 0.0);
  auto u_of = [](double x, int side) { return side == 0 ? 0.05 + 0.5 * x : 0.45 + 0.5 * x; };
  for (int side = 0; side < 2; ++side) {
    const Index first_uv = static_cast<Index>(m.uvs.size());
    for (int j = 0; j < 2; ++j)
      for (int i = side; i < side + 2; ++i) m.uvs.emplace_back(u_of(0.5 * i, side), 0.05 + 0.9 * j);
    const Index q[4] = {Index(side), Index(side + 1), Index(side + 4), Index(side + 3)};
    const Index t[4] = {first_uv, first_uv + 1, first_uv + 3, first_uv + 2};
    m.add_face(q, t, 4, 0, kNone);
  }
  const uv::SourceAtlas atlas(triangulate(m), {});
  ASSERT_EQ(atlas.num_charts(), 2u);
  const Index left = atlas.chart(atlas.locate(Vec3(0.25, 0.5, 0)).triangle);
  const Index right = atlas.chart(atlas.locate(Vec3(0.75, 0.5, 0)).triangle);
  ASSERT_NE(left, right);
  uv::UVSurface s;
  s.points = {Vec3(0.5, 0.4, 0), Vec3(0.5, 0.6, 0), Vec3(0.55, 0.5, 0), Vec3(0.45, 0.5, 0), Vec3(0.6, 0.45, 0),
              Vec3(0.6, 0.55, 0)};
  const Index A = 0, B = 1, C = 2, D = 3, E = 4, F = 5;
  s.triangles = {{D, A, B}, {A, C, B}, {A, E, C}, {C, F, B}};
  s.chart = {left, left, right, right};
  s.created.assign(4, 0);
  for (std::size_t t = 0; t < 4; ++t) {
    std::array<Vec2, 3> uv;
    for (int k = 0; k < 3; ++k) uv[k] = atlas.uv_at(atlas.locate(s.points[s.triangles[t][k]], Vec3::UnitZ(), s.chart[t]));
    s.uvs.push_back(uv);
  }
  s.seam_edges = {{A, C}, {C, B}};
  const metrics::UVFidelityOptions fo = sheet_figures();
  auto worst = [&](Index t, const std::array<Vec2, 3>& uv) {
    double w = 0;
    const Triangle& tri = s.triangles[t];
    const std::array<Vec3, 4> weights = {Vec3(1, 1, 1) / 3.0, Vec3(2, 1, 1) / 4.0, Vec3(1, 2, 1) / 4.0, Vec3(1, 1, 2) / 4.0};
    for (const Vec3& b : weights) {
      const Vec3 x = b[0] * s.points[tri[0]] + b[1] * s.points[tri[1]] + b[2] * s.points[tri[2]];
      w = std::max(w, metrics::sample_error(atlas, x, Vec3::UnitZ(), b[0] * uv[0] + b[1] * uv[1] + b[2] * uv[2], fo));
    }
    return w;
  };
  ASSERT_GT(worst(1, s.uvs[1]), 20.0);
  const uv::UVSurface before = s;
  std::vector<Index> asked;
  const std::size_t changed = uv::relabel_seam_triangles(
      atlas, s,
      [&](Index t) {
        asked.push_back(t);
        return worst(t, s.uvs[t]) > fo.broken_texels;
      },
      worst);
  EXPECT_EQ(asked.size(), 4u);  // every triangle with UVs is offered
  EXPECT_EQ(changed, 1u);
  EXPECT_EQ(s.chart[1], right);
  EXPECT_LT(worst(1, s.uvs[1]), 0.5);
  for (Index t : {Index(0), Index(2), Index(3)}) {
    EXPECT_EQ(s.chart[t], before.chart[t]);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(s.uvs[t][k], before.uvs[t][k]);
  }
  EXPECT_EQ(s.points, before.points);
  EXPECT_EQ(s.triangles, before.triangles);
  // The seam now runs between L and X; X and the right triangles share their corners' UVs.
  std::set<std::pair<Index, Index>> seams;
  for (const auto& [a, b] : s.seam_edges) seams.insert(std::minmax(a, b));
  EXPECT_EQ(seams, (std::set<std::pair<Index, Index>>{{A, B}}));
  // A triangle whose error no chart halves stays as it is.
  uv::UVSurface again = s;
  EXPECT_EQ(uv::relabel_seam_triangles(atlas, again, [](Index) { return true; }, worst), 0u);
  EXPECT_EQ(again.chart, s.chart);
}

TEST(UVFidelity, OrientationIsJudgedAgainstTheSheetWhoseUVsTheFaceCarries) {
  // Two overlapping unit squares facing +z, 0.5e-3 apart, each its own chart: the lower one's UVs
  // keep its orientation, the upper one's are mirrored. A face just under the upper sheet (its
  // closest host) carries the lower sheet's UVs, as where two sheets of a model overlap: it is
  // not flipped. The same face with its UVs mirrored about their centroid is.
  Mesh m;
  m.part_names = {"sheets"};
  for (int sheet = 0; sheet < 2; ++sheet)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        m.points.emplace_back(i, j, 0.5e-3 * sheet);
        m.uvs.emplace_back(sheet == 0 ? 0.05 + 0.4 * i : 0.95 - 0.4 * i, 0.05 + 0.4 * j);
      }
  for (Index sheet = 0; sheet < 2; ++sheet) {
    const Index q[4] = {4 * sheet, 4 * sheet + 1, 4 * sheet + 3, 4 * sheet + 2};
    m.add_face(q, q, 4, 0, kNone);
  }
  const uv::SourceAtlas atlas(triangulate(m), {});
  ASSERT_EQ(atlas.num_charts(), 2u);
  const std::array<Vec3, 3> corners = {Vec3(0.2, 0.2, 0.4e-3), Vec3(0.7, 0.3, 0.4e-3), Vec3(0.4, 0.8, 0.4e-3)};
  ASSERT_GT(atlas.locate(corners[0], Vec3(0, 0, 1)).point.z(), 0.25e-3);  // the upper sheet is the closer
  uv::UVSurface target;
  add_mapped_triangle(target, corners, 0.4, false);  // the lower sheet's UVs
  add_mapped_triangle(target, corners, 0.4, true);
  const metrics::UVFidelityOptions fo = sheet_figures();
  const metrics::UVFidelity f = metrics::measure_uv_fidelity(atlas, target, fo);
  EXPECT_LT(f.faces[0].max_error, 0.01);
  EXPECT_FALSE(f.faces[0].flipped);
  EXPECT_TRUE(f.faces[1].flipped);
  EXPECT_EQ(f.transferred.flipped_faces, 1u);
}

TEST(UVFidelity, OrientationIsJudgedAgainstASourceFaceFacingTheFaceWhereOneMatchesAsWell) {
  // The unit sheet with a pleat: one small steep triangle turned away from the faces over the
  // sheet (its normal's z -0.4), its UVs continuing the sheet's as a fold's middle layer does
  // (positive UV area, so mirrored against the sheet's), through the centroid of a face over the
  // sheet, where its UVs equal the face's. The face carries the sheet's UVs 0.3 texel off: the
  // pleat matches its centroid better than the sheet, but the rest of its samples match the
  // sheet, which faces it, so the face is judged against the sheet and is not flipped (judged
  // against the pleat, whose back it would be over, it was). The same face mirrored still is.
  Mesh m = unit_sheet();
  const std::array<Vec3, 3> up = {Vec3(0.2, 0.2, 0.4e-3), Vec3(0.7, 0.3, 0.4e-3), Vec3(0.4, 0.8, 0.4e-3)};
  const Vec3 centroid = (up[0] + up[1] + up[2]) / 3.0;
  const double offset = 0.3 / 1024;  // in u, 0.3 texel
  const Vec3 across(0, 1, 0), down_slope(0.4, 0, std::sqrt(1 - 0.16));  // the pleat's plane
  // The pleat's u is the sheet's mirrored about x = mirror, chosen to equal the face's at the centroid.
  const double mirror = ((0.05 + 0.9 * centroid.x() + offset - 0.05) / 0.9 + centroid.x()) / 2;
  const Index first = static_cast<Index>(m.points.size());
  for (const auto& [a, b] : {std::pair{-1.0, -1.0}, {0.0, 1.0}, {1.0, -1.0}}) {
    const Vec3 p = centroid + 0.004 * (a * down_slope + b * across);
    m.points.push_back(p);
    m.uvs.emplace_back(0.05 + 0.9 * (2 * mirror - p.x()), 0.05 + 0.9 * p.y());
  }
  const Index pleat[3] = {first, first + 1, first + 2};
  m.add_face(pleat, pleat, 3, 0, kNone);
  const uv::SourceAtlas atlas(m, {});
  const Index back = 2;
  ASSERT_EQ(atlas.triangles().size(), 3u);
  ASSERT_NEAR(atlas.normal(back).z(), -0.4, 1e-9);
  ASSERT_GT(atlas.uv_area2(back), 0);
  ASSERT_GT(atlas.uv_area2(0), 0);
  uv::UVSurface target;
  add_mapped_triangle(target, up, 0.9, false);
  add_mapped_triangle(target, up, 0.9, true);
  for (auto& uv : target.uvs)
    for (Vec2& x : uv) x.x() += offset;
  const metrics::UVFidelity f = metrics::measure_uv_fidelity(atlas, target, sheet_figures());
  EXPECT_NEAR(f.faces[0].max_error, 0.3, 0.01);
  EXPECT_FALSE(f.faces[0].flipped);
  EXPECT_TRUE(f.faces[1].flipped);
  EXPECT_EQ(f.transferred.flipped_faces, 1u);
  EXPECT_EQ(f.transferred.faces_over_host_backs, 0u);
}

TEST(UVFidelity, AFaceOverTheBackOfItsHostCarriesItsUVsMirroredWithoutBeingFlipped) {
  // One sheet over the unit square (z = 0, facing up, UV = 0.05 + 0.9 (x, y)) and three target
  // faces just over it: one facing up with the host's UVs; one facing down (the back of the sheet
  // that stage 1 thickens into a shell) with the host's UVs, which its reversed corners carry
  // mirrored, as the texture is seen from behind: not flipped; and one facing down whose UVs are
  // mirrored back to keep the host's orientation: flipped.
  const uv::SourceAtlas atlas(unit_sheet(), {});
  ASSERT_GT(atlas.normal(0).z(), 0.9);
  uv::UVSurface target;
  const std::array<Vec3, 3> up = {Vec3(0.2, 0.2, 0.4e-3), Vec3(0.7, 0.3, 0.4e-3), Vec3(0.4, 0.8, 0.4e-3)};
  const std::array<Vec3, 3> down = {up[0], up[2], up[1]};
  add_mapped_triangle(target, up, 0.9, false);
  add_mapped_triangle(target, down, 0.9, false);
  add_mapped_triangle(target, down, 0.9, true);
  const metrics::UVFidelity f = metrics::measure_uv_fidelity(atlas, target, sheet_figures());
  EXPECT_LT(f.faces[0].max_error, 0.01);
  EXPECT_LT(f.faces[1].max_error, 0.01);
  EXPECT_FALSE(f.faces[0].flipped);
  EXPECT_FALSE(f.faces[1].flipped);
  EXPECT_TRUE(f.faces[2].flipped);
  EXPECT_EQ(f.transferred.flipped_faces, 1u);
  EXPECT_EQ(f.transferred.faces_over_host_backs, 2u);
}

TEST(UVFidelity, AFlipFinerThanATexelIsCountedApart) {
  // One sheet over the unit square (UV = 0.05 + 0.9 (x, y), 922 texels per unit at 1024^2) and
  // two target faces over it with their UVs mirrored: one 0.5 wide (a flip anyone sees), one
  // under a thousandth (0.2 texel^2 of UV area, where it should have as little: it shows a
  // texel whichever way it turns).
  const uv::SourceAtlas atlas(unit_sheet(), {});
  ASSERT_GT(atlas.normal(0).z(), 0.9);
  uv::UVSurface target;
  add_mapped_triangle(target, {Vec3(0.2, 0.2, 0), Vec3(0.7, 0.3, 0), Vec3(0.4, 0.8, 0)}, 0.9, true);
  add_mapped_triangle(target, {Vec3(0.2, 0.2, 0), Vec3(0.2007, 0.2003, 0), Vec3(0.2004, 0.2008, 0)}, 0.9, true);
  const metrics::UVFidelity f = metrics::measure_uv_fidelity(atlas, target, sheet_figures());
  EXPECT_TRUE(f.faces[0].flipped);
  EXPECT_FALSE(f.faces[1].flipped);
  EXPECT_LT(f.faces[1].max_error, 1.0);  // its corners a fraction of a texel off, as its samples tell
  EXPECT_EQ(f.transferred.flipped_faces, 1u);
  EXPECT_EQ(f.transferred.flipped_sub_texel_faces, 1u);
  EXPECT_EQ(f.transferred.density_sub_texel, 1u);
}

TEST(UVFidelity, DensityIsJudgedAgainstTheHostsUnderTheFaceAndNotBelowTheTexel) {
  // One chart over the unit square in z = 0 as three strips along x; the middle strip
  // (x in [0.49, 0.51]) is compressed 20 times in u, as a sliver of a real atlas can be.
  Mesh m;
  m.part_names = {"strip"};
  const double xs[4] = {0, 0.49, 0.51, 1};
  auto u_of = [](double x) { return x <= 0.49 ? 0.1 * x : x <= 0.51 ? 0.049 + 0.005 * (x - 0.49) : 0.0491 + 0.1 * (x - 0.51); };
  for (int j = 0; j < 2; ++j)
    for (double x : xs) {
      m.points.emplace_back(x, j, 0.0);
      m.uvs.emplace_back(u_of(x), 0.1 * j);
    }
  for (Index i = 0; i < 3; ++i) {
    const Index q[4] = {i, i + 1, i + 5, i + 4};
    m.add_face(q, q, 4, 0, kNone);
  }
  const uv::SourceAtlas atlas(triangulate(m), {});
  // Three target faces, their corners' UVs the source's: a large one whose centroid lies in the
  // compressed strip, the same with its UVs stretched 3 times about its centroid, and a tiny
  // stretched one (under 1 texel^2 of UV area at 1024^2).
  uv::UVSurface target;
  auto add = [&](const std::array<Vec3, 3>& corners, double stretch) {
    const Index first = static_cast<Index>(target.points.size());
    std::array<Vec2, 3> uv;
    for (int k = 0; k < 3; ++k) {
      target.points.push_back(corners[k]);
      uv[k] = atlas.uv_at(atlas.locate(corners[k]));
    }
    const Vec2 centre = (uv[0] + uv[1] + uv[2]) / 3.0;
    for (Vec2& x : uv) x = centre + stretch * (x - centre);
    target.triangles.push_back({first, first + 1, first + 2});
    target.uvs.push_back(uv);
    target.chart.push_back(0);
    target.created.push_back(0);
  };
  add({Vec3(0.2, 0.2, 0), Vec3(0.75, 0.2, 0), Vec3(0.55, 0.8, 0)}, 1.0);
  add({Vec3(0.2, 0.2, 0), Vec3(0.75, 0.2, 0), Vec3(0.55, 0.8, 0)}, 3.0);
  add({Vec3(0.1, 0.1, 0), Vec3(0.104, 0.1, 0), Vec3(0.1, 0.104, 0)}, 3.0);
  const metrics::UVFidelityOptions fo = sheet_figures();
  const metrics::UVFidelity f = metrics::measure_uv_fidelity(atlas, target, fo);
  // Against the strip under its centroid alone the first face would be 19 times too dense.
  EXPECT_NEAR(f.faces[0].density_ratio, 1.0, 0.2);
  EXPECT_GT(f.faces[1].density_ratio, 8.0);
  EXPECT_EQ(f.transferred.density_faces, 2u);
  EXPECT_EQ(f.transferred.density_outside, 1u);
  EXPECT_EQ(f.transferred.density_sub_texel, 1u);
  EXPECT_GT(f.faces[2].density_ratio, 8.0);
  // The report names the face outside the band, its side of it and its UV area.
  EXPECT_EQ(f.transferred.density_below, 0u);
  const nlohmann::json d = metrics::to_json(f)["transferred"]["density_ratio"];
  EXPECT_EQ(d["outside_above"].get<std::size_t>(), 1u);
  EXPECT_EQ(d["outside_below"].get<std::size_t>(), 0u);
  ASSERT_EQ(d["worst_faces"].size(), 1u);
  EXPECT_EQ(d["worst_faces"][0]["face"].get<Index>(), 1u);
  EXPECT_NEAR(d["worst_faces"][0]["ratio"].get<double>(), f.faces[1].density_ratio, 1e-4);
  const double uv_texels2 = 0.5 * std::abs(signed_area2(target.uvs[1][0], target.uvs[1][1], target.uvs[1][2])) *
                            fo.texture_width * fo.texture_height;
  EXPECT_NEAR(d["worst_faces"][0]["uv_texels2"].get<double>(), uv_texels2, 1e-3 * uv_texels2);
}

/// A 5 x 5 grid over the unit square in z = 0, two charts either side of the seam x = 0.5 with
/// maps (x, y) and (x + 10, y). An inner vertex pushed next to the seam and a seam vertex slid
/// along it next to another make needles and caps.
uv::UVSurface grid_with_slivers() {
  uv::UVSurface s;
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 5; ++i) s.points.emplace_back(0.25 * i, 0.25 * j, 0.0);
  s.points[1 * 5 + 1] = Vec3(0.47, 0.26, 0);
  s.points[2 * 5 + 2] = Vec3(0.5, 0.735, 0);
  auto map = [](Index chart, const Vec3& p) { return Vec2(p.x() + (chart == 1 ? 10.0 : 0.0), p.y()); };
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const Index a = j * 5 + i, b = a + 1, c = a + 6, d = a + 5;
      const Index chart = i >= 2 ? 1 : 0;
      for (const Triangle& t : {Triangle{a, b, c}, Triangle{a, c, d}}) {
        s.triangles.push_back(t);
        s.uvs.push_back({map(chart, s.points[t[0]]), map(chart, s.points[t[1]]), map(chart, s.points[t[2]])});
        s.chart.push_back(chart);
        s.created.push_back(0);
      }
    }
  return s;
}

TEST(Slivers, FlipsCollapsesAndMovesKeepTheChartsTheSeamAndTheUVMap) {
  uv::UVSurface s = grid_with_slivers();
  auto map = [](Index chart, const Vec3& p) { return Vec2(p.x() + (chart == 1 ? 10.0 : 0.0), p.y()); };
  auto min_angle = [](const uv::UVSurface& m) {
    double worst = 180;
    for (const Triangle& t : m.triangles)
      for (int k = 0; k < 3; ++k) {
        const Vec3 u = m.points[t[(k + 1) % 3]] - m.points[t[k]], v = m.points[t[(k + 2) % 3]] - m.points[t[k]];
        worst = std::min(worst, std::acos(u.normalized().dot(v.normalized())) * 180 / 3.14159265358979);
      }
    return worst;
  };
  const double before = min_angle(s);
  // The cut's counters pass through (the report's second pass reads them after the clean-up).
  s.snapped_vertices = 3, s.split_edges = 5, s.inserted_junctions = 7, s.same_host_triangles = 11, s.jump_cuts = 13;
  s.folding_snaps = 17, s.intersecting_pairs = 19, s.kink_cuts = 23;
  uv::SliverOptions o;
  o.seam_uv_tolerance = 1e-3;
  o.max_collapse_length = 0.05;
  const uv::SliverStats stats = uv::remove_slivers(s, o);
  EXPECT_GE(stats.slivers_before, 4u);
  EXPECT_LT(stats.slivers_after, stats.slivers_before);
  EXPECT_GT(stats.flips + stats.collapses + stats.seam_collapses + stats.moves, 0u);
  EXPECT_EQ(stats.slivers_after, 0u);
  EXPECT_GT(min_angle(s), before + 5);
  EXPECT_EQ(s.uvs.size(), s.triangles.size());
  EXPECT_EQ(s.snapped_vertices, 3u);
  EXPECT_EQ(s.split_edges, 5u);
  EXPECT_EQ(s.inserted_junctions, 7u);
  EXPECT_EQ(s.same_host_triangles, 11u);
  EXPECT_EQ(s.jump_cuts, 13u);
  EXPECT_EQ(s.folding_snaps, 17u);
  EXPECT_EQ(s.intersecting_pairs, 19u);
  EXPECT_EQ(s.kink_cuts, 23u);
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    const Triangle& f = s.triangles[t];
    const Vec3 n = (s.points[f[1]] - s.points[f[0]]).cross(s.points[f[2]] - s.points[f[0]]);
    EXPECT_GT(n.z(), 0.0) << "triangle " << t << " turned over";
    const Vec3 centroid = (s.points[f[0]] + s.points[f[1]] + s.points[f[2]]) / 3.0;
    EXPECT_EQ(s.chart[t], centroid.x() > 0.5 ? 1u : 0u) << "triangle " << t;
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT((s.uvs[t][k] - map(s.chart[t], s.points[f[k]])).norm(), 1e-9) << "triangle " << t << " corner " << k;
      if (s.chart[t] == 1) {
        EXPECT_GE(s.points[f[k]].x(), 0.5 - 1e-12);
      } else {
        EXPECT_LE(s.points[f[k]].x(), 0.5 + 1e-12);
      }
    }
  }
  EXPECT_FALSE(s.seam_edges.empty());
  for (const auto& [a, b] : s.seam_edges) {
    EXPECT_NEAR(s.points[a].x(), 0.5, 1e-12);
    EXPECT_NEAR(s.points[b].x(), 0.5, 1e-12);
  }
}

TEST(Slivers, NoTriangleIsMadeOverTheOtherChartWhereTheSourceSeamBendsAwayFromTheCut) {
  // The same grid, but the source's seam bulges into chart 0, to x = 0.4 at y = 0.5: the cut's
  // seam points there lie on a chord of it, and the clean-up may not make triangles of chart 0
  // that reach past the bulge (the sofa tongue: 400 texels off).
  auto chart_at = [](const Vec3& x, const Vec3&) -> Index {
    return x.x() > 0.5 - 0.1 * std::max(0.0, 1.0 - std::abs(x.y() - 0.5) / 0.4) ? 1 : 0;
  };
  const uv::UVSurface input = grid_with_slivers();
  std::set<std::array<Vec3, 3>, bool (*)(const std::array<Vec3, 3>&, const std::array<Vec3, 3>&)> kept(
      [](const std::array<Vec3, 3>& a, const std::array<Vec3, 3>& b) {
        return std::lexicographical_compare(a.begin(), a.end(), b.begin(), b.end(), [](const Vec3& x, const Vec3& y) {
          return std::lexicographical_compare(x.data(), x.data() + 3, y.data(), y.data() + 3);
        });
      });
  auto corners = [](const uv::UVSurface& m, const Triangle& t) {
    return std::array<Vec3, 3>{m.points[t[0]], m.points[t[1]], m.points[t[2]]};
  };
  for (const Triangle& t : input.triangles) kept.insert(corners(input, t));
  uv::SliverOptions o;
  o.seam_uv_tolerance = 1e-3;
  o.max_collapse_length = 0.05;
  uv::UVSurface blind = input;
  const uv::SliverStats without = uv::remove_slivers(blind, o);
  o.outside_chart = [&](const Vec3& x, const Vec3& n, Index chart) { return chart_at(x, n) != chart; };
  uv::UVSurface s = input;
  const uv::SliverStats with = uv::remove_slivers(s, o);
  EXPECT_GT(with.flips + with.collapses + with.seam_collapses + with.moves, 0u);
  EXPECT_GT(without.flips + without.collapses + without.seam_collapses + without.moves, 0u);
  // Triangles the clean-up made with a point of their inside in another chart.
  auto made_across = [&](const uv::UVSurface& m, std::size_t* changed) {
    std::size_t across = 0;
    *changed = 0;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      if (kept.count(corners(m, m.triangles[t]))) continue;  // as the cut left it
      ++*changed;
      const std::array<Vec3, 3> x = corners(m, m.triangles[t]);
      const Vec3 g = (x[0] + x[1] + x[2]) / 3.0;
      bool off = false;
      for (const Vec3& p : {g, Vec3(0.5 * (g + x[0])), Vec3(0.5 * (g + x[1])), Vec3(0.5 * (g + x[2]))})
        off = off || chart_at(p, Vec3::UnitZ()) != m.chart[t];
      across += off;
    }
    return across;
  };
  std::size_t changed_blind = 0, changed = 0;
  EXPECT_GT(made_across(blind, &changed_blind), 0u);
  EXPECT_EQ(made_across(s, &changed), 0u);
  EXPECT_GT(changed, 0u);
}

/// A flat square [-1, 1]^2 in two charts, x < 0 and x > 0, a quarter of the atlas apart at their
/// seam x = 0: u = (x + 1) / 4 on the left, 0.5 + x / 4 on the right, v = y / 2 + 0.5.
Mesh square_in_two_charts() {
  Mesh square;
  square.part_names = {"square"};
  square.points = {{-1, -1, 0}, {0, -1, 0}, {1, -1, 0}, {-1, 1, 0}, {0, 1, 0}, {1, 1, 0}};
  for (const Index p : {0, 1, 4, 3}) square.uvs.emplace_back((square.points[p].x() + 1) / 4, square.points[p].y() / 2 + 0.5);
  for (const Index p : {1, 2, 5, 4}) square.uvs.emplace_back(0.5 + square.points[p].x() / 4, square.points[p].y() / 2 + 0.5);
  const Index left[4] = {0, 1, 4, 3}, right[4] = {1, 2, 5, 4}, left_uv[4] = {0, 1, 2, 3}, right_uv[4] = {4, 5, 6, 7};
  square.add_face(left, left_uv, 4, 0, kNone);
  square.add_face(right, right_uv, 4, 0, kNone);
  return square;
}

/// The worst UV error (texels, at 1024^2) of face t of a flat surface in the plane z = 0 over
/// six interior points, as the figures judge a sample (match tolerance 1e-3).
double flat_face_error(const uv::SourceAtlas& atlas, const uv::UVSurface& s, std::size_t t) {
  metrics::UVFidelityOptions fo;
  fo.match_tolerance = 1e-3;
  double e = 0;
  const Triangle& f = s.triangles[t];
  for (const double w0 : {0.1, 0.3, 0.6})
    for (const double w1 : {0.1, 0.3}) {
      const double w2 = 1 - w0 - w1;
      e = std::max(e, metrics::sample_error(atlas, w0 * s.points[f[0]] + w1 * s.points[f[1]] + w2 * s.points[f[2]], Vec3::UnitZ(),
                                            w0 * s.uvs[t][0] + w1 * s.uvs[t][1] + w2 * s.uvs[t][2], fo));
    }
  return e;
}

/// After an off-chart cut of the two-chart square (X: x < 0, Y: x > 0): every face exact, every
/// face at a point of \p in_x in X and at a point of \p in_y in Y, and another call on every face
/// changes nothing.
void expect_cut_along_the_seam(const uv::SourceAtlas& atlas, uv::UVSurface& s, const std::vector<Index>& in_x,
                               const std::vector<Index>& in_y, const uv::OffChartOptions& oo) {
  const Index X = atlas.chart(atlas.locate(Vec3(-0.5, 0, 0)).triangle), Y = atlas.chart(atlas.locate(Vec3(0.5, 0, 0)).triangle);
  auto at_any = [](const Triangle& f, const std::vector<Index>& points) {
    return std::any_of(points.begin(), points.end(), [&](Index p) { return std::count(f.begin(), f.end(), p) > 0; });
  };
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    EXPECT_LT(flat_face_error(atlas, s, t), 0.01) << "face " << t;
    if (at_any(s.triangles[t], in_x)) {
      EXPECT_EQ(s.chart[t], X) << "face " << t;
    }
    if (at_any(s.triangles[t], in_y)) {
      EXPECT_EQ(s.chart[t], Y) << "face " << t;
    }
  }
  const uv::OffChartResult again = uv::split_off_chart_corners(atlas, s, std::vector<char>(s.triangles.size(), 1), oo);
  EXPECT_EQ(again.faces + again.relabelled, 0u);
}

/// A sheet folded back on itself along x = 0 (a fin: face A the plane z = 0 for x in [-1, 0], face
/// B turning back from the fold line at 40 degrees, so their normals turn by 140 degrees), its
/// UVs one chart unrolled without stretch (u from arc length along the profile, v = y).
Mesh folded_fin() {
  Mesh m;
  m.part_names = {"fin"};
  const double c = std::cos(40 * M_PI / 180), s = std::sin(40 * M_PI / 180);
  const std::array<Vec3, 6> points = {Vec3(-1, 0, 0), Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(-1, 1, 0), Vec3(-c, 0, s), Vec3(-c, 1, s)};
  const std::array<double, 6> arc = {0, 1, 1, 0, 2, 2};
  for (int i = 0; i < 6; ++i) {
    m.points.push_back(points[i]);
    m.uvs.emplace_back(0.05 + 0.45 * arc[i], 0.05 + 0.9 * points[i].y());
  }
  const Index a[4] = {0, 1, 2, 3}, b[4] = {1, 4, 5, 2};
  m.add_face(a, a, 4, 0, kNone);
  m.add_face(b, b, 4, 0, kNone);
  return triangulate(m);
}

/// The fin's UV at a point of it (A: z = 0, else B).
Vec2 folded_fin_uv(const Vec3& x) {
  const double arc = x.z() < 1e-12 ? 1 + x.x() : 1 + x.z() / std::sin(40 * M_PI / 180);
  return Vec2(0.05 + 0.45 * arc, 0.05 + 0.9 * x.y());
}

TEST(Creases, ChordsOverASharpCreaseAreSplitAtItSoEachTriangleLiesOnOneFace) {
  // A strip of triangles over the fin, one row of points on A and one on B, both 0.3 from the
  // fold: every triangle is a chord through the inside of the fin, its corners' UVs exact but
  // its UV density (the unrolled width 0.6 over a chord of 0.21) about three times the source's
  // and its middle a hundred texels off. Every edge crossing the fold is split on it, so that
  // every triangle lies on A or on B, exact.
  const uv::SourceAtlas atlas(folded_fin(), {});
  ASSERT_EQ(atlas.num_charts(), 1u);
  const double c = std::cos(40 * M_PI / 180), s = std::sin(40 * M_PI / 180);
  uv::UVSurface target;
  constexpr int kRows = 5;
  for (int i = 0; i < kRows; ++i) {
    const double y = 0.1 + 0.2 * i;
    target.points.emplace_back(-0.3, y, 0.0);         // 2i: on A
    target.points.emplace_back(-0.3 * c, y, 0.3 * s);  // 2i + 1: on B
  }
  for (Index i = 0; i + 1 < kRows; ++i) {
    const Index a0 = 2 * i, b0 = 2 * i + 1, a1 = 2 * i + 2, b1 = 2 * i + 3;
    for (const Triangle& t : {Triangle{a0, b0, b1}, Triangle{a0, b1, a1}}) {
      target.triangles.push_back(t);
      target.uvs.push_back({folded_fin_uv(target.points[t[0]]), folded_fin_uv(target.points[t[1]]), folded_fin_uv(target.points[t[2]])});
      target.chart.push_back(atlas.chart(0));
      target.created.push_back(0);
    }
  }
  const metrics::UVFidelityOptions fo = sheet_figures();
  const metrics::UVFidelity before = metrics::measure_uv_fidelity(atlas, target, fo);
  ASSERT_EQ(before.transferred.density_outside, target.triangles.size());
  ASSERT_EQ(before.transferred.flipped_faces, 0u);
  const uv::CreaseStats stats = uv::align_with_creases(atlas, target, fo, {});
  EXPECT_EQ(stats.crease_edges, 1u);
  EXPECT_EQ(stats.split_edges, 9u);  // the five rungs and four diagonals
  EXPECT_EQ(target.points.size(), 2u * kRows + 9u);
  EXPECT_EQ(target.triangles.size(), 3u * 2 * (kRows - 1));  // each triangle in three
  const metrics::UVFidelity after = metrics::measure_uv_fidelity(atlas, target, fo);
  EXPECT_EQ(after.transferred.flipped_faces, 0u);
  EXPECT_EQ(after.transferred.density_outside, 0u);
  std::size_t on_one_face = 0;
  for (std::size_t t = 0; t < target.triangles.size(); ++t) {
    bool on_a = true, on_b = true;
    for (int k = 0; k < 3; ++k) {
      const Vec3& x = target.points[target.triangles[t][k]];
      on_a = on_a && std::abs(x.z()) < 1e-12;
      on_b = on_b && std::abs(x.x() * s + x.z() * c) < 1e-12;  // B: the plane through the fold line at 40 degrees
      EXPECT_LT((target.uvs[t][k] - folded_fin_uv(x)).norm(), 1e-9) << "face " << t << " corner " << k;
    }
    if (!(on_a || on_b)) continue;
    ++on_one_face;
    EXPECT_LT(after.faces[t].max_error, 0.01) << "face " << t;
    EXPECT_NEAR(after.faces[t].density_ratio, 1.0, 1e-6) << "face " << t;
  }
  EXPECT_EQ(on_one_face, target.triangles.size());
  EXPECT_LT(after.transferred.max, 0.01);
  EXPECT_EQ(stats.changed, std::vector<char>(target.triangles.size(), 1));
}

TEST(FlippedFaces, AFlippedFaceOfAFewTexelsTakesItsSourceFacesMapWhereThatMovesItsCornersLittle) {
  // The unit sheet (922 texels per unit at 1024^2) and three faces over it with their UVs
  // mirrored: one 0.0018 wide (1.2 texel^2, its corners up to 1.8 texels off), one 0.5 wide
  // (corners hundreds of texels off: a face that straddles a seam, not a fold, is not mended so),
  // and a small one labelled with a chart the source face is not of. With the moves capped at
  // 2 texels only the first takes the source face's map: its UVs are then the source's at its
  // corners, and it is no longer flipped.
  const uv::SourceAtlas atlas(unit_sheet(), {});
  uv::UVSurface target;
  add_mapped_triangle(target, {Vec3(0.3, 0.3, 0), Vec3(0.3018, 0.30045, 0), Vec3(0.30072, 0.3018, 0)}, 0.9, true);
  add_mapped_triangle(target, {Vec3(0.2, 0.2, 0), Vec3(0.7, 0.3, 0), Vec3(0.4, 0.8, 0)}, 0.9, true);
  add_mapped_triangle(target, {Vec3(0.6, 0.6, 0), Vec3(0.6018, 0.60045, 0), Vec3(0.60072, 0.6018, 0)}, 0.9, true);
  target.chart[2] = 1;
  const metrics::UVFidelityOptions fo = sheet_figures();
  const metrics::UVFidelity before = metrics::measure_uv_fidelity(atlas, target, fo);
  std::vector<std::pair<Index, Index>> flipped;
  for (Index t = 0; t < 3; ++t) {
    ASSERT_TRUE(before.faces[t].flipped) << t;
    ASSERT_NE(before.faces[t].judged_against, kNone);
    const Triangle& f = target.triangles[t];
    const Vec3 middle = (target.points[f[0]] + target.points[f[1]] + target.points[f[2]]) / 3.0;
    EXPECT_EQ(before.faces[t].judged_against, atlas.locate(middle).triangle);
    flipped.emplace_back(t, before.faces[t].judged_against);
  }
  EXPECT_LT(before.faces[0].max_error, 1.5);
  const uv::UVSurface unchanged = target;
  EXPECT_EQ(uv::take_source_face_maps(atlas, target, flipped, 2.0 / 1024), std::vector<Index>{0});
  for (int k = 0; k < 3; ++k) {
    const Vec3& x = target.points[target.triangles[0][k]];
    EXPECT_NEAR(target.uvs[0][k].x(), 0.05 + 0.9 * x.x(), 1e-12);
    EXPECT_NEAR(target.uvs[0][k].y(), 0.05 + 0.9 * x.y(), 1e-12);
  }
  EXPECT_EQ(target.uvs[1], unchanged.uvs[1]);
  EXPECT_EQ(target.uvs[2], unchanged.uvs[2]);
  const metrics::UVFidelity after = metrics::measure_uv_fidelity(atlas, target, fo);
  EXPECT_FALSE(after.faces[0].flipped);
  EXPECT_LT(after.faces[0].max_error, 0.01);
  EXPECT_TRUE(after.faces[1].flipped);
  EXPECT_EQ(after.transferred.flipped_faces, 2u);
}

TEST(FlippedFaces, AFlippedFaceTakesTheMapOfTheChartsFaceUnderItWhereTheGivenOnesWouldMoveItTooFar) {
  // The unit square as two triangles of one chart whose maps differ: the UV of (1, 0), a corner
  // of the lower one only, moved by 0.05 in u (46 texels). A small face in the upper triangle
  // with its UVs mirrored, given the lower triangle as its source face (as a face across a crease
  // of a coarse source can be): the lower map moves its corners by about 18 texels, the upper
  // one, the chart's face under its corners, by under 2: it takes the upper one.
  Mesh m;
  m.part_names = {"square"};
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)}) {
    m.points.push_back(x);
    m.uvs.emplace_back(0.05 + 0.9 * x.x(), 0.05 + 0.9 * x.y());
  }
  m.uvs[1].x() += 0.05;
  const Index lower[3] = {0, 1, 2}, upper[3] = {0, 2, 3};
  m.add_face(lower, lower, 3, 0, kNone);
  m.add_face(upper, upper, 3, 0, kNone);
  const uv::SourceAtlas atlas(m, {});
  ASSERT_EQ(atlas.num_charts(), 1u);
  const Index below = atlas.locate(Vec3(0.8, 0.2, 0)).triangle, under = atlas.locate(Vec3(0.2, 0.6, 0)).triangle;
  ASSERT_NE(below, under);
  uv::UVSurface target;
  add_mapped_triangle(target, {Vec3(0.2, 0.6, 0), Vec3(0.2018, 0.60045, 0), Vec3(0.20072, 0.6018, 0)}, 0.9, true);
  const double far = (atlas.uv_extended(below, target.points[0]) - atlas.uv_extended(under, target.points[0])).norm();
  EXPECT_GT(far * 1024, 15.0);
  EXPECT_EQ(uv::take_source_face_maps(atlas, target, {{0, below}}, 2.0 / 1024), std::vector<Index>{0});
  for (int k = 0; k < 3; ++k) {
    const Vec3& x = target.points[target.triangles[0][k]];
    EXPECT_NEAR(target.uvs[0][k].x(), 0.05 + 0.9 * x.x(), 1e-12);
    EXPECT_NEAR(target.uvs[0][k].y(), 0.05 + 0.9 * x.y(), 1e-12);
  }
  EXPECT_FALSE(metrics::measure_uv_fidelity(atlas, target, sheet_figures()).faces[0].flipped);
}

TEST(OffChart, AFaceReachingAcrossASeamAtOneCornerIsCutAlongItAndAFaceInsideAnotherChartTakesIt) {
  // A flat square [-1, 1]^2 in two charts, x < 0 (X) and x > 0 (Y), far apart in the atlas. A
  // face of chart X has two corners in X (one on the seam) and one at x = 0.3 in Y, so its UVs
  // there are X's map extended over the seam, as are the face's across its stray edge.
  const uv::SourceAtlas atlas(triangulate(square_in_two_charts()), {});
  ASSERT_EQ(atlas.num_charts(), 2u);
  const Index X = atlas.chart(atlas.locate(Vec3(-0.5, 0, 0)).triangle), Y = atlas.chart(atlas.locate(Vec3(0.5, 0, 0)).triangle);
  ASSERT_NE(X, Y);
  uv::UVSurface s;
  s.points = {{-0.5, 0.2, 0}, {0.3, 0.3, 0}, {0, 0.8, 0}, {0, -0.6, 0}, {0.2, 0.9, 0}, {0.6, 0.5, 0}};
  const Index q = 0, stray = 1, on_seam = 2;
  auto add = [&](const Triangle& t, Index chart) { add_face_in_chart(s, atlas, t, chart); };
  add({q, stray, on_seam}, X);   // reaches into Y at one corner
  add({stray, q, 3}, X);         // across the stray edge
  add({stray, 5, 4}, X);         // wholly in Y, labelled X
  add({on_seam, stray, 4}, Y);   // the stray corner's side of the seam (a neighbour of the others)
  auto face_error = [&](std::size_t t) { return flat_face_error(atlas, s, t); };
  EXPECT_GT(face_error(0), 50.0);
  EXPECT_GT(face_error(2), 50.0);
  uv::OffChartOptions oo;
  oo.tolerance = 1e-3;
  oo.stray_distance = 0.05;
  const uv::OffChartResult r = uv::split_off_chart_corners(atlas, s, {1, 0, 1, 0}, oo);
  EXPECT_EQ(r.faces, 2u);
  EXPECT_EQ(r.relabelled, 1u);
  ASSERT_EQ(s.triangles.size(), 6u);
  ASSERT_EQ(s.points.size(), 7u);
  // The split point: where the stray edge crosses x = 0 (5/8 of the way from q).
  EXPECT_NEAR(s.points[6].x(), 0.0, 1e-6);
  EXPECT_NEAR(s.points[6].y(), 0.2625, 1e-6);
  EXPECT_EQ(s.chart[2], Y);
  std::size_t in_y_with_stray = 0;
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    EXPECT_LT(face_error(t), 0.01) << "face " << t;
    const auto& f = s.triangles[t];
    if (std::count(f.begin(), f.end(), stray) && s.chart[t] == Y) ++in_y_with_stray;
  }
  // The stray halves of the face and of the one across (its third corner on the seam), the
  // relabelled face, the Y face.
  EXPECT_EQ(in_y_with_stray, 4u);
  // The seams now run along the split: the edge (m, on_seam) between the two halves.
  const auto seam = std::make_pair(std::min<Index>(6, on_seam), std::max<Index>(6, on_seam));
  EXPECT_NE(std::find(s.seam_edges.begin(), s.seam_edges.end(), seam), s.seam_edges.end());
}

TEST(OffChart, AFaceReachingAcrossASeamAtTwoCornersIsCutAlongItInTwoCalls) {
  // The square of two charts, x < 0 (X) and x > 0 (Y). A face of chart X has one corner in X and
  // two in Y; the faces across its edges from the corner in X are X's too, their third corners
  // on the seam. The first call cuts the edge to the first stray corner where it crosses the
  // seam (the face's other stray corner stays with the half in X), the second the other edge.
  const uv::SourceAtlas atlas(triangulate(square_in_two_charts()), {});
  const Index X = atlas.chart(atlas.locate(Vec3(-0.5, 0, 0)).triangle), Y = atlas.chart(atlas.locate(Vec3(0.5, 0, 0)).triangle);
  ASSERT_NE(X, Y);
  uv::UVSurface s;
  s.points = {{-0.5, 0.2, 0}, {0.4, -0.4, 0}, {0.3, 0.3, 0}, {0, -0.9, 0}, {0, 0.9, 0}, {0.8, 0, 0}};
  const Index q = 0, first_stray = 1, second_stray = 2;
  auto add = [&](const Triangle& t, Index chart) { add_face_in_chart(s, atlas, t, chart); };
  add({q, first_stray, second_stray}, X);  // in Y at two corners
  add({first_stray, q, 3}, X);             // across the edge to the first stray corner
  add({q, second_stray, 4}, X);            // across the edge to the second
  add({second_stray, first_stray, 5}, Y);  // the stray corners' side of the seam
  auto face_error = [&](std::size_t t) { return flat_face_error(atlas, s, t); };
  for (std::size_t t = 0; t < 3; ++t) EXPECT_GT(face_error(t), 50.0) << "face " << t;
  uv::OffChartOptions oo;
  oo.tolerance = 1e-3;
  oo.stray_distance = 0.05;
  // Only the face with two corners off its chart is a candidate: the faces across, one corner
  // off theirs, would otherwise cut it from their side first.
  const uv::OffChartResult first = uv::split_off_chart_corners(atlas, s, {1, 0, 0, 0}, oo);
  EXPECT_EQ(first.faces, 2u);
  ASSERT_EQ(s.triangles.size(), 6u);
  ASSERT_EQ(s.points.size(), 7u);
  // Where q -> first_stray crosses x = 0: 5/9 of the way, y = 0.2 - 0.6 * 5/9.
  EXPECT_NEAR(s.points[6].x(), 0.0, 1e-6);
  EXPECT_NEAR(s.points[6].y(), 0.2 - 0.6 * 5 / 9.0, 1e-6);
  // Mended: the halves of the face across the cut edge. Still broken: the half in X, which keeps
  // the second stray corner, and the face across the other edge (not a candidate).
  std::size_t broken = 0;
  for (std::size_t t = 0; t < s.triangles.size(); ++t) broken += face_error(t) > 4;
  EXPECT_EQ(broken, 2u);
  EXPECT_GT(face_error(0), 4.0);
  EXPECT_GT(face_error(2), 4.0);
  const uv::OffChartResult second = uv::split_off_chart_corners(atlas, s, std::vector<char>(s.triangles.size(), 1), oo);
  EXPECT_EQ(second.faces, 2u);
  ASSERT_EQ(s.triangles.size(), 8u);
  ASSERT_EQ(s.points.size(), 8u);
  EXPECT_NEAR(s.points[7].x(), 0.0, 1e-6);
  EXPECT_NEAR(s.points[7].y(), 0.2625, 1e-6);  // 5/8 of the way from q to second_stray
  // Every face with a stray corner now lies in Y, every face with q in X; a third call finds
  // nothing left to cut.
  expect_cut_along_the_seam(atlas, s, {q}, {first_stray, second_stray}, oo);
}

TEST(OffChart, AFaceWhoseCornerTheSeamCutsOffIsCutAlongBothEdges) {
  // The square of two charts, x < 0 (X) and x > 0 (Y). A face of chart X has two corners inside
  // X (neither on the seam) and one in Y: the seam crosses both edges to that corner. Both are
  // cut, and the corner's triangle takes Y; the faces across those edges, X's too with their
  // third corners on the seam, are split there, their halves at the stray corner taking Y.
  const uv::SourceAtlas atlas(triangulate(square_in_two_charts()), {});
  const Index X = atlas.chart(atlas.locate(Vec3(-0.5, 0, 0)).triangle), Y = atlas.chart(atlas.locate(Vec3(0.5, 0, 0)).triangle);
  ASSERT_NE(X, Y);
  uv::UVSurface s;
  s.points = {{-0.5, 0.6, 0}, {-0.4, -0.5, 0}, {0.3, 0.1, 0}, {0, 0.9, 0}, {0, -0.9, 0}, {-0.9, 0, 0}};
  const Index q1 = 0, q2 = 1, stray = 2;
  auto add = [&](const Triangle& t, Index chart) { add_face_in_chart(s, atlas, t, chart); };
  add({q1, q2, stray}, X);  // the stray corner across the seam
  add({stray, q1, 3}, X);   // across the edge q1 - stray
  add({q2, stray, 4}, X);   // across the edge q2 - stray
  add({q2, q1, 5}, X);      // across the edge inside X
  auto face_error = [&](std::size_t t) { return flat_face_error(atlas, s, t); };
  for (std::size_t t = 0; t < 3; ++t) EXPECT_GT(face_error(t), 50.0) << "face " << t;
  uv::OffChartOptions oo;
  oo.tolerance = 1e-3;
  oo.stray_distance = 0.05;
  const uv::OffChartResult r = uv::split_off_chart_corners(atlas, s, {1, 0, 0, 0}, oo);
  EXPECT_EQ(r.faces, 4u);
  ASSERT_EQ(s.triangles.size(), 8u);
  ASSERT_EQ(s.points.size(), 8u);
  // Where q1 -> stray crosses x = 0 (5/8 of the way), then q2 -> stray (4/7 of the way).
  EXPECT_NEAR(s.points[6].x(), 0.0, 1e-6);
  EXPECT_NEAR(s.points[6].y(), 0.6 - 0.5 * 5 / 8.0, 1e-6);
  EXPECT_NEAR(s.points[7].x(), 0.0, 1e-6);
  EXPECT_NEAR(s.points[7].y(), -0.5 + 0.6 * 4 / 7.0, 1e-6);
  expect_cut_along_the_seam(atlas, s, {q1, q2}, {stray}, oo);
}

TEST(OffChart, AFaceKnownBrokenIsCutWhereACornerLiesOffItsChartByLessThanTheStrayDistance) {
  // The square of two charts, x < 0 (X) and x > 0 (Y). A face of chart X reaches 0.04 into Y at
  // one corner, under the stray distance (0.05): flagged as one of the faces at seam points,
  // most of which are right, it stays; flagged as known broken (its UVs there are X's map
  // extended, a quarter of the atlas off), it is cut along the seam.
  const uv::SourceAtlas atlas(triangulate(square_in_two_charts()), {});
  const Index X = atlas.chart(atlas.locate(Vec3(-0.5, 0, 0)).triangle), Y = atlas.chart(atlas.locate(Vec3(0.5, 0, 0)).triangle);
  ASSERT_NE(X, Y);
  uv::UVSurface s;
  s.points = {{-0.5, 0.2, 0}, {0.04, 0.3, 0}, {0, 0.8, 0}, {0, -0.6, 0}, {0.2, 0.9, 0}};
  const Index q = 0, stray = 1, on_seam = 2;
  auto add = [&](const Triangle& t, Index chart) { add_face_in_chart(s, atlas, t, chart); };
  add({q, stray, on_seam}, X);  // 0.04 into Y at one corner
  add({stray, q, 3}, X);        // across the stray edge
  add({on_seam, stray, 4}, Y);  // the stray corner's side of the seam
  auto face_error = [&](std::size_t t) { return flat_face_error(atlas, s, t); };
  auto y_uv = [&](Index p) { return atlas.uv_at(atlas.locate(s.points[p], Vec3::UnitZ(), Y)); };
  EXPECT_GT((s.uvs[0][1] - y_uv(stray)).norm(), 0.25);  // X's UV at its closest point: 266 texels at 1024^2
  uv::OffChartOptions oo;
  oo.tolerance = 1e-3;
  oo.stray_distance = 0.05;
  const uv::OffChartResult at_a_seam = uv::split_off_chart_corners(atlas, s, {1, 1, 1}, oo);
  EXPECT_EQ(at_a_seam.faces + at_a_seam.relabelled, 0u);
  ASSERT_EQ(s.triangles.size(), 3u);
  const uv::OffChartResult broken = uv::split_off_chart_corners(atlas, s, {uv::kBrokenCandidate, 1, 1}, oo);
  EXPECT_EQ(broken.faces, 2u);
  ASSERT_EQ(s.triangles.size(), 5u);
  ASSERT_EQ(s.points.size(), 6u);
  // Where q -> stray crosses x = 0: 0.5 / 0.54 of the way.
  EXPECT_NEAR(s.points[5].x(), 0.0, 1e-6);
  EXPECT_NEAR(s.points[5].y(), 0.2 + 0.1 * 0.5 / 0.54, 1e-6);
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    EXPECT_LT(face_error(t), 0.01) << "face " << t;
    const auto& f = s.triangles[t];
    if (const auto at = std::find(f.begin(), f.end(), stray); at != f.end()) {
      EXPECT_EQ(s.chart[t], Y) << "face " << t;
      EXPECT_LT((s.uvs[t][at - f.begin()] - y_uv(stray)).norm(), 1e-9) << "face " << t;
    }
  }
}

/// A flat square fan of four triangles around the origin (right, top, left and bottom of it),
/// each its own chart in its own corner of the atlas: four seams meet at the origin.
const Vec3 kFanRim[4] = {{1, -1, 0}, {1, 1, 0}, {-1, 1, 0}, {-1, -1, 0}};
Mesh fan_of_four_charts() {
  Mesh fan;
  fan.part_names = {"fan"};
  fan.points = {Vec3::Zero(), kFanRim[0], kFanRim[1], kFanRim[2], kFanRim[3]};
  for (Index k = 0; k < 4; ++k) {
    const Vec2 offset(0.5 * (k % 2), 0.5 * (k / 2));
    const Index p[3] = {0, k + 1, (k + 1) % 4 + 1};
    Index u[3];
    for (int i = 0; i < 3; ++i) {
      u[i] = static_cast<Index>(fan.uvs.size());
      fan.uvs.push_back(offset + Vec2(0.25, 0.25) + 0.2 * fan.points[p[i]].head<2>());
    }
    fan.add_face(p, u, 3, 0, kNone);
  }
  return fan;
}

TEST(OntoSource, AJunctionOffThePointWhereItsChartsMeetMovesThere) {
  // The fan of four charts. The target is the same fan with its junction 0.08 to the right,
  // inside the right-hand chart: the other three faces reach into it with their own charts'
  // UVs (a broken face, several texels off). The junction goes back there.
  const Vec3* rim = kFanRim;
  const uv::SourceAtlas atlas(fan_of_four_charts(), {});
  ASSERT_EQ(atlas.num_charts(), 4u);
  uv::UVSurface s;
  s.points = {Vec3(0.08, 0, 0), rim[0], rim[1], rim[2], rim[3]};
  for (Index k = 0; k < 4; ++k) {
    const Triangle t{0, k + 1, (k + 1) % 4 + 1};
    add_face_in_chart(s, atlas, t, atlas.chart(atlas.locate(Vec3(0.5 * (rim[k] + rim[(k + 1) % 4]) * 0.9), Vec3::UnitZ()).triangle));
  }
  metrics::UVFidelityOptions fo;
  fo.match_tolerance = 1e-3;
  auto worst = [&] {
    double e = 0;
    for (std::size_t t = 0; t < s.triangles.size(); ++t)
      for (const double w0 : {0.2, 0.6})
        for (const double w1 : {0.2, 0.3}) {
          const Triangle& f = s.triangles[t];
          const double w2 = 1 - w0 - w1;
          e = std::max(e, metrics::sample_error(atlas, w0 * s.points[f[0]] + w1 * s.points[f[1]] + w2 * s.points[f[2]],
                                                Vec3::UnitZ(), w0 * s.uvs[t][0] + w1 * s.uvs[t][1] + w2 * s.uvs[t][2], fo));
        }
    return e;
  };
  EXPECT_GT(worst(), 4.0);
  uv::OntoSourceOptions oo;
  oo.reach = 0.02;  // too short for the junction's move
  oo.min_offset = 1e-4;
  uv::UVSurface unmoved = s;
  EXPECT_EQ(uv::move_onto_source(atlas, s, fo, oo), 0u);
  oo.junction_reach = 0.2;
  EXPECT_EQ(uv::move_onto_source(atlas, s, fo, oo), 1u);
  EXPECT_NEAR(s.points[0].norm(), 0.0, 1e-12);
  EXPECT_LT(worst(), 0.01);
  // Out of the junction's reach it stays.
  s = unmoved;
  oo.junction_reach = 0.05;
  EXPECT_EQ(uv::move_onto_source(atlas, s, fo, oo), 0u);
  EXPECT_EQ(s.points[0], Vec3(0.08, 0, 0));
}

TEST(OntoSource, SeamlessPointsAboveARidgeMoveOntoItAndTheirFacesMatchTheSourceMap) {
  // A roof z = -|x| (a 90-degree ridge along y) with one chart, its UVs the roof unfolded. A
  // target strip over it whose ridge points float 0.05 above the ridge: each face's closest
  // points bend away from its linear UVs (by about 12 texels of 1024); on the ridge they do not.
  const uv::SourceAtlas atlas(roof_with_one_chart(), {});
  ASSERT_EQ(atlas.num_charts(), 1u);
  uv::UVSurface s;
  for (int j = 0; j <= 2; ++j)
    for (const double x : {-0.5, 0.0, 0.5}) s.points.emplace_back(x, 0.25 + 0.25 * j, x == 0.0 ? 0.05 : -0.5);
  for (Index j = 0; j < 2; ++j)
    for (Index i = 0; i < 2; ++i) {
      const Index a = 3 * j + i, b = a + 1, c = a + 4, d = a + 3;
      for (const Triangle& t : {Triangle{a, b, c}, Triangle{a, c, d}}) s.triangles.push_back(t);
    }
  for (const Triangle& t : s.triangles) {
    std::array<Vec2, 3> uv;
    for (int k = 0; k < 3; ++k) uv[k] = atlas.uv_at(atlas.locate(s.points[t[k]]));
    s.uvs.push_back(uv);
    s.chart.push_back(0);
    s.created.push_back(0);
  }
  metrics::UVFidelityOptions fo;
  fo.match_tolerance = 1e-3;
  auto worst = [&] {
    double e = 0;
    for (std::size_t t = 0; t < s.triangles.size(); ++t) {
      const Triangle& f = s.triangles[t];
      const Vec3 n = (s.points[f[1]] - s.points[f[0]]).cross(s.points[f[2]] - s.points[f[0]]).normalized();
      for (const double w0 : {0.1, 0.3, 0.6})
        for (const double w1 : {0.1, 0.3}) {
          const double w2 = 1 - w0 - w1;
          e = std::max(e, metrics::sample_error(atlas, w0 * s.points[f[0]] + w1 * s.points[f[1]] + w2 * s.points[f[2]], n,
                                                w0 * s.uvs[t][0] + w1 * s.uvs[t][1] + w2 * s.uvs[t][2], fo));
        }
    }
    return e;
  };
  const double before = worst();
  EXPECT_GT(before, 4.0);
  uv::OntoSourceOptions oo;
  oo.reach = 0.2;
  oo.min_offset = 1e-4;
  EXPECT_EQ(uv::move_onto_source(atlas, s, fo, oo), 3u);
  for (int j = 0; j <= 2; ++j) {
    EXPECT_NEAR(s.points[3 * j + 1].z(), 0.0, 1e-9) << "ridge point " << j;
    EXPECT_NEAR(s.points[3 * j].z(), -0.5, 1e-12) << "points on the source stay";
  }
  EXPECT_LT(worst(), 0.05);
  // A neighbour's clearance over the ridge keeps the points where they are.
  for (int j = 0; j <= 2; ++j) s.points[3 * j + 1].z() = 0.05;
  oo.keep_out_of = [](const Vec3& x) { return std::abs(x.x()) < 0.1; };
  EXPECT_EQ(uv::move_onto_source(atlas, s, fo, oo), 0u);
}

/// Re-cuts face 0 of \p s, over a flat source (tolerance 1e-3).
uv::RecutResult recut_first_face(const uv::SourceAtlas& atlas, uv::UVSurface& s) {
  uv::RecutOptions ro;
  ro.tolerance = 1e-3;
  return uv::recut_faces(atlas, s, {0}, ro);
}

TEST(Recut, AFaceOverFourChartsIsTiledByTheSourceTrianglesUnderItAndItsNeighboursKeepTheirMaps) {
  // The fan of four charts (right, top, left, bottom of the origin). A target face with a corner
  // in each of the right, top and left charts covers the junction and a wedge of the bottom
  // chart along its lower edge; labelled with the right-hand chart, it is hundreds of texels off
  // over the other three. The faces across its edges are labelled so too.
  const uv::SourceAtlas atlas(fan_of_four_charts(), {});
  ASSERT_EQ(atlas.num_charts(), 4u);
  auto chart_at = [&](double x, double y) { return atlas.chart(atlas.locate(Vec3(x, y, 0), Vec3::UnitZ()).triangle); };
  const Index right = chart_at(0.5, 0), top = chart_at(0, 0.5), left = chart_at(-0.5, 0), bottom = chart_at(0, -0.5);
  uv::UVSurface s;
  s.points = {{-0.3, -0.15, 0}, {0.3, -0.15, 0}, {0, 0.35, 0}, {0, -0.6, 0}, {0.6, 0.35, 0}, {-0.6, 0.35, 0}};
  add_face_in_chart(s, atlas, {0, 1, 2}, right);
  add_face_in_chart(s, atlas, {1, 0, 3}, bottom);
  add_face_in_chart(s, atlas, {2, 1, 4}, right);
  add_face_in_chart(s, atlas, {0, 2, 5}, left);
  const uv::UVSurface before = s;
  EXPECT_GT(flat_face_error(atlas, s, 0), 100.0);
  const uv::RecutResult r = recut_first_face(atlas, s);
  EXPECT_EQ(r.faces, 1u);
  EXPECT_EQ(r.neighbours, 3u);
  EXPECT_EQ(r.refused, 0u);
  // The junction inside, two points on the lower edge (where x = +-y meets y = -0.15) and one on
  // each upper edge (where they meet it at 0.5625 of the way from its start).
  ASSERT_EQ(s.points.size(), 11u);
  const std::vector<Vec3> made = {{0, 0, 0}, {0.15, -0.15, 0}, {-0.15, -0.15, 0}, {0.13125, 0.13125, 0}, {-0.13125, 0.13125, 0}};
  for (const Vec3& x : made)
    EXPECT_TRUE(std::any_of(s.points.begin() + 6, s.points.end(), [&](const Vec3& p) { return (p - x).norm() < 1e-12; }))
        << x.transpose();
  // The face's pieces: two triangles in each of the right, top and left charts, one in the
  // bottom one, each exact; the faces across: one more triangle per point on their edge.
  ASSERT_EQ(s.triangles.size(), 14u);
  std::map<Index, int> pieces;
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    ASSERT_NE(r.origin[t], kNone) << "face " << t;
    if (r.split_across[t]) continue;
    ++pieces[s.chart[t]];
    EXPECT_LT(flat_face_error(atlas, s, t), 0.01) << "face " << t;
  }
  EXPECT_EQ(pieces, (std::map<Index, int>{{right, 2}, {top, 2}, {left, 2}, {bottom, 1}}));
  // Every part of a face across gives each of its corners the UV the whole face gave that point.
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    if (!r.split_across[t]) continue;
    const Index from = std::find_if(before.triangles.begin() + 1, before.triangles.end(), [&](const Triangle& g) {
                         return std::count(g.begin(), g.end(), s.triangles[t][2]) > 0;
                       }) - before.triangles.begin();
    ASSERT_LT(from, 4u);
    const Triangle& g = before.triangles[from];
    EXPECT_EQ(s.chart[t], before.chart[from]);
    for (int k = 0; k < 3; ++k) {
      const Vec3& x = s.points[s.triangles[t][k]];
      Vec3 w;
      closest_point_on_triangle(x, before.points[g[0]], before.points[g[1]], before.points[g[2]], &w);
      const Vec2 uv = w[0] * before.uvs[from][0] + w[1] * before.uvs[from][1] + w[2] * before.uvs[from][2];
      EXPECT_LT((s.uvs[t][k] - uv).norm(), 1e-12) << "face " << t << " corner " << k;
    }
  }
  // The seams run from the junction to the four points on the face's edges.
  const Index junction = static_cast<Index>(std::find_if(s.points.begin(), s.points.end(), [](const Vec3& p) { return p.norm() < 1e-12; }) -
                                            s.points.begin());
  std::size_t from_junction = 0;
  for (const auto& [a, b] : s.seam_edges) from_junction += a == junction || b == junction;
  EXPECT_EQ(from_junction, 4u);
}

TEST(Recut, PiecesThatMeetAtAPointOnlyOneOfThemHasTileTheFace) {
  // A source with a T-vertex, as artists' meshes have: a left square [-1, 0] x [-1, 1] in one
  // chart, whose edge x = 0 runs whole, and a right one in another, whose three triangles meet at
  // (0, 0) on that edge. A face across x = 0 is cut into pieces that meet along it, the right
  // ones at (0, 0), a point the left piece's edge passes through without a corner there. Then
  // the T-vertex a hair off that edge (2e-7, of edges of length 2), as where clip lines of
  // different prisms meet only nearly: the face still tiles.
  for (const double off : {0.0, 2e-7}) {
    SCOPED_TRACE(off);
    Mesh m;
    m.part_names = {"t_vertex"};
    m.points = {{-1, -1, 0}, {0, -1, 0}, {0, 1, 0}, {-1, 1, 0}, {1, -1, 0}, {1, 1, 0}, {off, 0, 0}};
    const Index faces[5][3] = {{0, 1, 2}, {0, 2, 3}, {1, 4, 6}, {6, 4, 5}, {6, 5, 2}};
    for (int f = 0; f < 5; ++f) {
      const Vec2 offset(f < 2 ? 0.25 : 0.75, 0.25);
      Index u[3];
      for (int i = 0; i < 3; ++i) {
        u[i] = static_cast<Index>(m.uvs.size());
        m.uvs.push_back(offset + 0.2 * m.points[faces[f][i]].head<2>());
      }
      m.add_face(faces[f], u, 3, 0, kNone);
    }
    const uv::SourceAtlas atlas(triangulate(m), {});
    ASSERT_EQ(atlas.num_charts(), 2u);
    for (Index t = 0; t < atlas.size(); ++t) ASSERT_GT(atlas.normal(t).z(), 0.99) << "source triangle " << t;
    uv::UVSurface s;
    s.points = {{-0.5, -0.6, 0}, {0.6, -0.6, 0}, {0, 0.7, 0}, {0, -0.9, 0}, {0.7, 0.6, 0}, {-0.7, 0.6, 0}};
    const Index left = atlas.chart(atlas.locate(Vec3(-0.5, 0, 0), Vec3::UnitZ()).triangle);
    const Index right = atlas.chart(atlas.locate(Vec3(0.5, 0, 0), Vec3::UnitZ()).triangle);
    add_face_in_chart(s, atlas, {0, 1, 2}, left);
    add_face_in_chart(s, atlas, {1, 0, 3}, left);  // the faces across its edges, split there
    add_face_in_chart(s, atlas, {2, 1, 4}, right);
    add_face_in_chart(s, atlas, {0, 2, 5}, left);
    EXPECT_GT(flat_face_error(atlas, s, 0), 50.0);
    const uv::RecutResult r = recut_first_face(atlas, s);
    EXPECT_EQ(r.refused, 0u);
    ASSERT_EQ(r.faces, 1u);
    // Every piece exact, on its own source triangle's map; the T-vertex is a corner of pieces on
    // both sides.
    std::set<Index> charts, at_t_vertex;
    for (std::size_t t = 0; t < s.triangles.size(); ++t) {
      if (r.origin[t] == kNone || r.split_across[t]) continue;
      EXPECT_LT(flat_face_error(atlas, s, t), 0.01) << "face " << t;
      charts.insert(s.chart[t]);
      for (const Index v : s.triangles[t])
        if ((s.points[v] - m.points[6]).norm() < 1e-12) at_t_vertex.insert(s.chart[t]);
    }
    EXPECT_EQ(charts, (std::set<Index>{left, right}));
    EXPECT_EQ(at_t_vertex, charts);
  }
}

TEST(Recut, AFaceAcrossARimOfTheSourceIsCutAlongItAndItsPartPastTheRimIsCreated) {
  // An open sheet [-1, 0] x [-1, 1], one chart mapped u = 0.6 + 0.2 x, v = 0.5 + 0.2 y, and a face
  // across its rim x = 0, as a face of stage 1's surface across the rim of a hole it capped: the
  // part past the rim has no source under it (its closest source points are on the rim).
  Mesh m;
  m.part_names = {"sheet"};
  m.points = {{-1, -1, 0}, {0, -1, 0}, {0, 1, 0}, {-1, 1, 0}};
  auto map = [](const Vec3& x) { return Vec2(0.6 + 0.2 * x.x(), 0.5 + 0.2 * x.y()); };
  for (const Vec3& x : m.points) m.uvs.push_back(map(x));
  const Index quad[4] = {0, 1, 2, 3};
  m.add_face(quad, quad, 4, 0, kNone);
  const uv::SourceAtlas atlas(triangulate(m), {});
  for (Index t = 0; t < atlas.size(); ++t) ASSERT_GT(atlas.normal(t).z(), 0.99) << "source triangle " << t;
  uv::UVSurface s;
  s.points = {{-0.5, -0.5, 0}, {0.4, -0.3, 0}, {-0.3, 0.6, 0}, {-0.1, -0.9, 0}, {0.5, 0.4, 0}, {-0.8, 0.2, 0}};
  const Index chart = atlas.chart(0);
  add_face_in_chart(s, atlas, {0, 1, 2}, chart);
  add_face_in_chart(s, atlas, {1, 0, 3}, chart);  // the faces across its edges, split there
  add_face_in_chart(s, atlas, {2, 1, 4}, chart);
  add_face_in_chart(s, atlas, {0, 2, 5}, chart);
  // Without a rim reach the closest-point pieces fall short of the face: left as it was.
  uv::UVSurface short_of = s;
  const uv::RecutResult refused = recut_first_face(atlas, short_of);
  EXPECT_EQ(refused.faces, 0u);
  EXPECT_EQ(refused.refused, 1u);
  EXPECT_EQ(short_of.triangles, s.triangles);
  uv::RecutOptions ro;
  ro.tolerance = 1e-3;
  ro.rim_reach = 1;
  const uv::RecutResult r = uv::recut_faces(atlas, s, {0}, ro);
  ASSERT_EQ(r.faces, 1u);
  EXPECT_EQ(r.past_rim, 1u);
  EXPECT_EQ(r.refused, 0u);
  // Cut along the rim: the pieces over the sheet exact and transferred, those past it created;
  // all on the sheet's map (past the rim extended), so no UV jumps at the rim.
  std::size_t over = 0, past = 0;
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    if (r.origin[t] == kNone || r.split_across[t]) continue;
    double lo = 1, hi = -1;
    for (int k = 0; k < 3; ++k) {
      const Vec3& x = s.points[s.triangles[t][k]];
      lo = std::min(lo, x.x());
      hi = std::max(hi, x.x());
      EXPECT_LT((s.uvs[t][k] - map(x)).norm(), 1e-9) << "face " << t << " corner " << k;
    }
    EXPECT_FALSE(lo < -1e-9 && hi > 1e-9) << "face " << t << " across the rim";
    if (hi <= 1e-9) {
      ++over;
      EXPECT_EQ(s.created[t], 0) << "face " << t;
      EXPECT_LT(flat_face_error(atlas, s, t), 0.01) << "face " << t;
    } else {
      ++past;
      EXPECT_EQ(s.created[t], uv::kCreatedRim) << "face " << t;
    }
  }
  EXPECT_GE(over, 1u);
  EXPECT_GE(past, 1u);
}

TEST(Recut, AFaceWhollyOverAnotherChartTakesItsMapAndOneOverAHoleIsLeftAsItWas) {
  const uv::SourceAtlas atlas(fan_of_four_charts(), {});
  auto chart_at = [&](double x, double y) { return atlas.chart(atlas.locate(Vec3(x, y, 0), Vec3::UnitZ()).triangle); };
  uv::UVSurface s;
  // Inside the top chart, labelled with the right one; and a face reaching past the fan's rim,
  // where no source lies under it.
  s.points = {{-0.2, 0.6, 0}, {0.2, 0.6, 0}, {0, 0.8, 0}, {0.6, -0.2, 0}, {1.3, 0, 0}, {0.6, 0.2, 0}};
  add_face_in_chart(s, atlas, {0, 1, 2}, chart_at(0.5, 0));
  add_face_in_chart(s, atlas, {3, 4, 5}, chart_at(0.5, 0));
  const uv::UVSurface before = s;
  EXPECT_GT(flat_face_error(atlas, s, 0), 100.0);
  uv::RecutOptions ro;
  ro.tolerance = 1e-3;
  const uv::RecutResult r = uv::recut_faces(atlas, s, {0, 1}, ro);
  EXPECT_EQ(r.relabelled, 1u);
  EXPECT_EQ(r.faces, 0u);
  EXPECT_EQ(r.refused, 1u);
  ASSERT_EQ(s.triangles.size(), 2u);
  EXPECT_EQ(s.chart[0], chart_at(0, 0.5));
  EXPECT_LT(flat_face_error(atlas, s, 0), 0.01);
  EXPECT_EQ(s.uvs[1], before.uvs[1]);
  EXPECT_EQ(s.points.size(), before.points.size());
  EXPECT_THROW(uv::recut_faces(atlas, s, {0}, uv::RecutOptions{}), std::invalid_argument);
}

TEST(Recut, WhereTwoLayersOfTheSourceLieUnderAFaceItTakesTheNearerOnesMap) {
  // Two sheets over the same square, both facing up, 0.004 apart (the outer layers of a pleat,
  // a sheet doubled), each its own chart; between them two faces, one nearer each layer, each
  // carrying the other layer's UVs. Both layers lie within the tolerance of both faces and
  // cover them whole: the nearer one's map is the face's.
  Mesh m;
  m.part_names = {"layers"};
  for (const double z : {0.0, 0.004}) {
    const Index first = static_cast<Index>(m.points.size());
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        m.points.emplace_back(2 * i - 1, 2 * j - 1, z);
        m.uvs.emplace_back(Vec2(z > 0 ? 0.5 : 0, 0) + Vec2(0.25, 0.25) + 0.2 * Vec2(2 * i - 1, 2 * j - 1));
      }
    for (const auto& t : {std::array<Index, 3>{0, 1, 3}, std::array<Index, 3>{0, 3, 2}}) {
      const Index q[3] = {first + t[0], first + t[1], first + t[2]};
      m.add_face(q, q, 3, 0, kNone);
    }
  }
  const uv::SourceAtlas atlas(m, {});
  ASSERT_EQ(atlas.num_charts(), 2u);
  const Index lower = atlas.chart(atlas.locate(Vec3(0.3, -0.4, -0.001), Vec3::UnitZ()).triangle);
  const Index upper = atlas.chart(atlas.locate(Vec3(0.3, -0.4, 0.005), Vec3::UnitZ()).triangle);
  ASSERT_NE(lower, upper);
  uv::UVSurface s;
  s.points = {{0.1, -0.5, 0.003}, {0.6, -0.5, 0.003}, {0.6, 0, 0.003}, {0.1, -0.5, 0.001}, {0.6, -0.5, 0.001}, {0.6, 0, 0.001}};
  add_face_in_chart(s, atlas, {0, 1, 2}, lower);  // nearer the upper layer
  add_face_in_chart(s, atlas, {3, 4, 5}, upper);  // nearer the lower layer
  EXPECT_GT(flat_face_error(atlas, s, 0), 100.0);
  EXPECT_GT(flat_face_error(atlas, s, 1), 100.0);
  uv::RecutOptions ro;
  ro.tolerance = 0.01;
  const uv::RecutResult r = uv::recut_faces(atlas, s, {0, 1}, ro);
  EXPECT_EQ(r.relabelled, 2u);
  EXPECT_EQ(r.refused, 0u);
  ASSERT_EQ(s.triangles.size(), 2u);
  EXPECT_EQ(s.chart[0], upper);
  EXPECT_EQ(s.chart[1], lower);
  EXPECT_LT(flat_face_error(atlas, s, 0), 0.01);
  EXPECT_LT(flat_face_error(atlas, s, 1), 0.01);
}

TEST(Textures, SizesOfPngAndJpegAndTheMaterialsThatUseThem) {
  const auto png = image_size(std::string(SIMREADY_EXAMPLES_DIR) + "/capsules_checker.png");
  ASSERT_TRUE(png.has_value());
  EXPECT_GT((*png)[0], 0);
  EXPECT_FALSE(image_size(std::string(SIMREADY_EXAMPLES_DIR) + "/capsules.obj").has_value());
  SIMREADY_REQUIRE_MODEL(spider, "broken_uv/assimp_spider/spider.obj");
  const Mesh mesh = io::read_mesh(spider);
  const auto textures = diffuse_textures(mesh);
  ASSERT_FALSE(textures.empty());
  for (const auto& [material, file] : textures) {
    SCOPED_TRACE(material + " -> " + file);
    const auto size = image_size(file);
    ASSERT_TRUE(size.has_value());
    EXPECT_GT((*size)[0], 0);
    EXPECT_GT((*size)[1], 0);
  }
}

// The measurement is real: proximity transfer on spot smears the triangles across its seams.
TEST(UVTransfer, NearestOnSpotShowsBrokenFacesAndCutRemovesAlmostAll) {
  SIMREADY_REQUIRE_MODEL(path, "classic_uv/spot_triangulated.obj");
  const nlohmann::json nearest = convert_uv(path, "nearest");
  const nlohmann::json island = convert_uv(path, "island");
  const nlohmann::json cut = convert_uv(path, "cut");
  EXPECT_GT(transferred(nearest)["broken_faces_percent"].get<double>(), 2.0);
  EXPECT_GT(transferred(nearest)["texels"]["max"].get<double>(), 100.0);
  EXPECT_LT(transferred(island)["broken_faces_percent"].get<double>(), transferred(nearest)["broken_faces_percent"].get<double>());
  // cut: the figures measured at this commit (see the closing note), as regression bounds.
  const auto& c = transferred(cut);
  EXPECT_LT(c["broken_faces_percent"].get<double>(), 0.02);
  // Refined where the UVs inside a triangle strayed by more than a texel (8 texels at most
  // before, p99 0.87), then bisected where they stray by more than half a texel (p99 0.61 and
  // max 2.86 before, 0.45 and 2.14 after), and cut where the map jumps over the nostrils'
  // grooves, narrower than a voxel, which the surface bridges (max 1.95 measured; 1.84 since
  // the points off the source move onto it).
  EXPECT_LE(c["texels"]["max"].get<double>(), 2.0);
  const auto& onto = cut["parts"][0]["uv"]["cut"]["onto_source"];
  EXPECT_GT(onto["points_moved"].get<std::size_t>(), 100u);  // 285 measured
  EXPECT_FALSE(onto.contains("dropped"));
  EXPECT_GT(cut["parts"][0]["uv"]["cut"]["jump_cuts"].get<std::size_t>(), 10u);
  EXPECT_LE(c["texels"]["p99"].get<double>(), 0.5);
  EXPECT_LT(c["texels"]["p50"].get<double>(), 0.25);
  EXPECT_GE(cut["parts"][0]["uv"]["cut"]["refined_uv"]["rounds_kept"].get<int>(), 1);
  const auto& bisected = cut["parts"][0]["uv"]["cut"]["bisected_uv"];
  EXPECT_FALSE(bisected.contains("dropped"));
  EXPECT_GT(bisected["split_edges"].get<std::size_t>(), 1000u);
  EXPECT_LT(bisected["faces_over_tolerance"].get<std::size_t>(), bisected["first_faces_over_tolerance"].get<std::size_t>() / 2);
  // Slivers beside the seams whose UVs turned against their host took the host's map (14
  // flipped before), and the source's own folds are counted apart.
  EXPECT_EQ(c["flipped_faces"].get<std::size_t>(), 0u);
  // Density in [0.5, 2]: 99.95% measured, 99.98% since the faces outside the band take one
  // source face's map where it serves (23 -> 9 outside).
  EXPECT_GE(c["density_ratio"]["inside_percent"].get<double>(), 99.95);
  EXPECT_TRUE(cut["parts"][0]["uv"]["cut"]["one_source_face"]["kept"].get<bool>());
  EXPECT_TRUE(cut["total"]["simulation_ready"].get<bool>());
  EXPECT_TRUE(cut["parts"][0]["uv"]["cut"]["remeshed"].get<bool>());
  // No angle under 10 degrees (11.2 measured; 12.8 before the sliver clean-up kept every triangle
  // inside its chart and the jump bisection kept each side's host at a tie; 3.2 before the second
  // cut's slivers were cleaned).
  EXPECT_GE(cut["parts"][0]["quality"]["min_angle_degrees"].get<double>(), 10.0);
}

// The bisection mends triangles that stray because of their size. On the frog the whole map
// strays by a few texels (43% of its area is over half a texel after the cut's remesh), so
// halving triangles cuts that area by about a tenth per round and doubled the triangles in eight
// rounds (20840 -> 39524) while the faces over the tolerance rose (7371 -> 8048); it now stops
// after the first round that cuts the area by under a fifth.
TEST(UVTransfer, BisectionStopsWhereSmallerTrianglesDoNotHelp) {
  SIMREADY_REQUIRE_MODEL(path, "broken_uv/sofa_frog_body.obj");
  const nlohmann::json cut = convert_uv(path, "cut");
  const auto& part = cut["parts"][0];
  const auto& bisected = part["uv"]["cut"]["bisected_uv"];
  ASSERT_TRUE(bisected.contains("stopped")) << bisected.dump();
  EXPECT_GT(bisected["first_area_percent_over_tolerance"].get<double>(), 20.0);
  EXPECT_LE(bisected["rounds"].get<int>(), 2);
  const double before = bisected["first_triangles"].get<double>();
  EXPECT_LT(part["quality"]["triangles"].get<double>(), 1.25 * before);
  // Before it, the refinement keeps its rounds, judged by the broken faces' area and share,
  // not their number (276 -> 308 broken faces in round 1 dropped it by number): measured 0.81%
  // broken in the end, 1.24% when it was dropped. The map's kinks and folds (its midline's
  // mirrored texture) are cut before (29 edges of the source): 0.77% -> 0.37% broken.
  const auto& refined = part["uv"]["cut"]["refined_uv"];
  EXPECT_GE(refined["rounds_kept"].get<int>(), 1) << refined.dump();
  EXPECT_GT(part["uv"]["source_kink_edges"].get<std::size_t>(), 10u);
  // Its creases where the map bends are cut in one of two conversions (10 edges), and the one
  // with fewer broken faces kept: with them 0.229% against 0.239% without while the strips of
  // its hole caps within two voxels of the holes' rims counted as transferred surface; 0.036%
  // against 0.012% since they count as created and each face's samples are its own (the
  // figures judge the refinement's rounds too, which now keeps two).
  const auto& bends = part["uv"]["bend_cuts"];
  ASSERT_GT(bends.value("edges", 0), 0) << bends.dump();
  const bool with_fewer = bends["with"]["broken_faces_percent"].get<double>() < bends["without"]["broken_faces_percent"].get<double>();
  EXPECT_EQ(bends["kept"].get<bool>(), with_fewer) << bends.dump();
  // Last, broken and flipped faces that one source face's map serves better take it (7 -> 5
  // broken measured, 0.012%, max 9.9 -> 5.9 texels; 59 -> 16 flipped at the step, 13 in the
  // end; outside the density band 1552 -> 557, 98.34% in the figures). Before the hole caps'
  // strips counted as created: 93 -> 73 broken, 0.23% in the end, max 12.5, 19 flipped,
  // density 97.48%.
  const auto& one = part["uv"]["cut"]["one_source_face"];
  EXPECT_TRUE(one["kept"].get<bool>()) << one.dump();
  EXPECT_LT(one["broken_faces"]["after"].get<double>(), 0.9 * one["broken_faces"]["before"].get<double>()) << one.dump();
  EXPECT_LT(one["flipped_faces"]["after"].get<double>(), 0.5 * one["flipped_faces"]["before"].get<double>()) << one.dump();
  EXPECT_GT(transferred(cut)["density_ratio"]["inside_percent"].get<double>(), 98.0);
  // The faces past the rims of its 46 open boundary edges (the caps stage 1 put over its holes)
  // count as created: 689 rim faces, 163 by the walls' rule alone. The re-cut cuts the faces
  // across those rims along them (58 faces), their parts past the rims created: the last 5
  // broken faces, large ones across the rims of the holes at x = 7, go (max 5.85 -> 3.94).
  EXPECT_GT(part["uv"]["rim_faces"].get<std::size_t>(), 400u);
  EXPECT_GT(part["uv"]["cut"]["recut"]["past_rim"].get<std::size_t>(), 10u) << part["uv"]["cut"]["recut"].dump();
  EXPECT_LT(transferred(cut)["broken_faces_percent"].get<double>(), 0.005);
  EXPECT_TRUE(cut["total"]["simulation_ready"].get<bool>());
}

// sofa_man's remeshed cut met itself in 3 pairs of triangles after every remesh, made by the
// second cut (its snaps where seams converge, its needle clean-up pushing a triangle through a
// sheet a quarter voxel away); kept unremeshed it had 51 flipped faces and 95.04% of the faces
// with density in [0.5, 2]; the whole cut made again avoiding its own intersections verified
// with 2 broken faces. Now the second cut alone is made again so, on the last remesh: it
// verifies, and the whole cut is kept.
TEST(UVTransfer, ASecondCutThatMeetsItselfIsMadeAgainAvoidingItsOwnIntersections) {
  SIMREADY_REQUIRE_MODEL(path, "broken_uv/sofa_man.obj");
  const nlohmann::json r = convert_uv(path, "cut");
  EXPECT_TRUE(r["total"]["simulation_ready"].get<bool>());
  const auto& cut = r["parts"][0]["uv"]["cut"];
  EXPECT_FALSE(cut.contains("avoiding_intersections")) << cut.dump();
  EXPECT_TRUE(cut["second_pass"].value("avoiding_intersections", false)) << cut.dump();
  EXPECT_GT(cut["second_pass"]["folding_snaps"].get<std::size_t>(), 0u);  // refused, counted
  EXPECT_TRUE(cut["remeshed"].get<bool>());
  EXPECT_EQ(cut["second_pass"]["intersecting_pairs"].get<std::size_t>(), 0u);
  // Measured: no broken face, the worst 2.45 texels (the one broken face, 440 texels off, was a
  // sliver along a mirror seam with its inside across it: it took the other side's chart, and
  // since the re-cut it is tiled by the source triangles under it before that), 96.51% with
  // density in [0.5, 2], 1 flipped (62 before the 47 under a texel were counted apart, 15 before
  // the faces over a pleat were judged against the layer they lie over, 11 before 10 of them,
  // 0.1-3 texel^2, took a source face's map; the step bound by the error rather than the move
  // takes them first now, and leaves the flip step none).
  const auto& t = transferred(r);
  const nlohmann::json& recut = cut["recut"];
  EXPECT_TRUE(recut["kept"].get<bool>()) << recut.dump();
  EXPECT_EQ(recut["broken_faces"]["before"].get<std::size_t>(), 1u);
  EXPECT_EQ(recut["broken_faces"]["after"].get<std::size_t>(), 0u);
  EXPECT_EQ(t["broken_faces"].get<std::size_t>(), 0u);
  const nlohmann::json& one = cut["one_source_face"];
  EXPECT_TRUE(one["kept"].get<bool>()) << one.dump();
  EXPECT_GE(one["flipped_faces"]["before"].get<int>() - one["flipped_faces"]["after"].get<int>(), 8) << one.dump();
  EXPECT_LE(t["flipped_faces"].get<std::size_t>(), 3u);
  EXPECT_LT(t["texels"]["max"].get<double>(), 4.0);
  // Faces outside the density band take one source face's map too where it brings them into
  // the band (or nearer) at no larger error: over the rims of sheets stage 1 rounded, their
  // corners' closest points on one fold line, their UV triangles had collapsed (ratio under
  // 0.1); measured 518 -> 144 outside at the step, 96.90% -> 99.12% in the figures.
  EXPECT_GT(one["candidates"]["density"].get<int>(), 300) << one.dump();
  EXPECT_LT(one["density_outside"]["after"].get<double>(), 0.4 * one["density_outside"]["before"].get<double>()) << one.dump();
  EXPECT_GT(t["density_ratio"]["inside_percent"].get<double>(), 98.9);
  // The chords over its sharp creases: points moved or snapped onto them, kept with fewer faces
  // outside the density band (602 -> 537 at the step, 96.51% -> 96.87% in the figures).
  const nlohmann::json& creases = cut["creases"];
  EXPECT_TRUE(creases["kept"].get<bool>()) << creases.dump();
  EXPECT_GT(creases["moved_points"].get<std::size_t>() + creases["snapped_points"].get<std::size_t>(), 50u);
  EXPECT_LT(creases["density_outside"]["after"].get<double>(), 0.95 * creases["density_outside"]["before"].get<double>());
}

/// Model, bound on broken faces (%), bound on faces with density in [0.5, 2] (%), smallest angle,
/// bounds on the p99 and the largest error (texels) and on flipped faces (%).
struct CutBounds {
  const char* path;
  double broken_percent, density_inside_percent, min_angle_degrees, p99_texels, max_texels, flipped_percent;
};
void PrintTo(const CutBounds& b, std::ostream* os) { *os << b.path; }
class UVCutModel : public ::testing::TestWithParam<CutBounds> {};

TEST_P(UVCutModel, CutKeepsTheSeamsAndTheSurfaceSimulationReady) {
  SIMREADY_REQUIRE_MODEL(path, GetParam().path);
  const nlohmann::json cut = convert_uv(path, "cut");
  EXPECT_TRUE(cut["total"]["simulation_ready"].get<bool>());
  const auto& c = transferred(cut);
  EXPECT_GT(c["faces"].get<std::size_t>(), 1000u);
  EXPECT_LT(c["broken_faces_percent"].get<double>(), GetParam().broken_percent);
  EXPECT_GE(c["density_ratio"]["inside_percent"].get<double>(), GetParam().density_inside_percent);
  EXPECT_LE(c["texels"]["p99"].get<double>(), GetParam().p99_texels);
  EXPECT_LE(c["texels"]["max"].get<double>(), GetParam().max_texels);
  EXPECT_LE(100.0 * c["flipped_faces"].get<double>() / c["faces"].get<double>(), GetParam().flipped_percent);
  // The second cut's needles and caps are flipped, collapsed or moved away.
  for (const auto& p : cut["parts"])
    EXPECT_GT(p["quality"]["min_angle_degrees"].get<double>(), GetParam().min_angle_degrees) << p["name"];
  // The last re-cut of the faces over 2 texels says why when it had none to re-cut.
  // (Parts the cut fell back on island labelling for have no last steps.)
  for (const auto& p : cut["parts"]) {
    const nlohmann::json* last = &p["uv"];
    for (const char* key : {"cut", "last", "over_largest_error", "recut"})
      last = last && last->is_object() && last->contains(key) ? &(*last)[key] : nullptr;
    if (!last) continue;
    const double before = (*last)["max_texels"]["before"].get<double>();
    EXPECT_EQ(last->contains("skipped"), !(before > 2.0)) << last->dump();
  }
  // A part whose source has bend cuts was cut both with and without them: the one kept has no
  // more broken faces, and its figures are the part's (blub: its creases, cut, leave 0.6%).
  for (const auto& p : cut["parts"]) {
    if (!p["uv"].contains("bend_cuts")) continue;
    const auto& both = p["uv"]["bend_cuts"];
    const bool with = both["kept"].get<bool>();
    const auto &kept = both[with ? "with" : "without"], &other = both[with ? "without" : "with"];
    EXPECT_LE(kept["broken_faces_percent"].get<double>(), other["broken_faces_percent"].get<double>()) << both.dump();
    EXPECT_DOUBLE_EQ(kept["broken_faces_percent"].get<double>(),
                     p["uv"]["fidelity"]["transferred"]["broken_faces_percent"].get<double>());
  }
}

INSTANTIATE_TEST_SUITE_P(Data, UVCutModel,
                         // Measured: density in [0.5, 2] bob 100%, tongue 100%, body 99.61% (the
                         // acceptance's 99.9% not met yet), blub 95.6%; smallest angle bob 9.8,
                         // tongue 14.7, body 2.4, blub 8.7; p99 and max: bob 0.42 and 1.3 texels
                         // (of its 2048^2 texture; 0.77 and 2.35 before the bisection), tongue
                         // 0.34 and 1.22, body 0.34 and 15.4 (the closed lips). Broken faces: body
                         // 0.34% and blub 2.5% before the jumps inside a chart were cut (toes,
                         // lips, the rims of blub's fins, thinner than a voxel), 0.04% and 0.15%
                         // after. Flipped: body 145 (0.28%) and blub 336 (1.3%) while the bridges
                         // over closed gaps and the rims around blub's fins were measured as the
                         // source's surface, 47 (0.09%) and 141 (0.55%) since they are counted as
                         // created (the output is the same).
                         // Smallest angles since the cut splits edges from a seam over a strip:
                         // body 0.50 and blub 2.49, in clusters of points 0.01-0.06 voxel apart
                         // where three charts meet (the second cut's, which the sliver clean-up
                         // may not collapse); their place moved with the first cut's splits.
                         // Spot quadrangulated (its quads triangulated on reading): max 2.39
                         // texels where the 65-degree crease of the muzzle runs along a seam,
                         // 1.77 since the points off the source move onto it; density 99.906%,
                         // smallest angle 6.1.
                         // Spot quadrangulated: density 99.98% since the faces outside the
                         // band take one source face's map where it serves.
                         ::testing::Values(CutBounds{"classic_uv/bob_tri.obj", 0.1, 99.9, 8.0, 0.5, 2.0, 0.0},
                                           CutBounds{"classic_uv/spot_quadrangulated.obj", 0.01, 99.95, 5.0, 0.5, 2.0, 0.0},
                                           CutBounds{"anatomical_uv/sofa_tongue.obj", 0.5, 99.9, 12.0, 0.5, 2.0, 0.0},
                                           // body: 9 broken faces (0.018%), max 8.7 before the
                                           // faces over jumps of the map that the cut left whole
                                           // took one source face's map: 2 (0.004%), max 5.0;
                                           // flipped 9 -> 4 (0.008%) with the flipped ones.
                                           // density 99.66% -> 99.84% since faces outside the
                                           // band take one source face's map where it serves.
                                           CutBounds{"anatomical_uv/makehuman_body_only_EXTRACTED.obj", 0.01, 99.75, 0.4, 0.5, 8.0, 0.02},
                                           // blub: 0.093% broken (24 faces), 18 flipped
                                           // before the re-cut took the nearer of two
                                           // layers of the source under a face (its fins'
                                           // tips): 0.027% (7), 14 flipped, max 26.3; with
                                           // one source face's map over the rims of its
                                           // fins, 0.004% (1), max 25.3, and 4 flipped
                                           // (0.016%; 14 before); none broken, max 3.9, since
                                           // that face is cut by its closest points (smallest
                                           // angle 3.53 -> 1.66, a piece of it); density
                                           // 95.74% -> 96.56% by one source face's map,
                                           // 97.78% (3 flipped) since the walls round the
                                           // rims of its fins count as created (uv.rim_faces
                                           // 457, past the 75-degree rule's). With each face's
                                           // samples its own, one face over the mouth (a corner
                                           // 60 texels off across the fold of two sheets) came
                                           // out broken, 21.9 texels, until the re-cut's pieces
                                           // met at T-junctions too: none broken, max 3.97,
                                           // 97.65%, 5 flipped (0.0196%), angle 1.47 (a piece).
                                           CutBounds{"classic_uv/blub_control_mesh.obj", 0.001, 97.5, 1.4, 2.0, 4.0, 0.02},
                                           // The milk truck (glTF, three parts): 4 broken
                                           // faces, max 40.1 texels (chords over its plates
                                           // thinner than a voxel, wrapped by one chart) before
                                           // one source face's map served three and the fourth
                                           // was cut by its closest points: none, max 3.3; p99
                                           // 0.40, density 98.98% (99.06% by one source
                                           // face's map), smallest angle 0.55; 99.09% with
                                           // the walls round its rims created (uv.rim_faces
                                           // 41);
                                           // max 1.94 since the faces over 2 texels are re-cut
                                           // last.
                                           CutBounds{"classic_uv/CesiumMilkTruck.glb", 0.001, 99.0, 0.4, 0.5, 2.0, 0.01},
                                           // sofa_raptor: 2 broken faces (max 9.0 texels),
                                           // chords over its plates thinner than a voxel, before
                                           // they took one source face's map: none, max 2.9;
                                           // p99 0.41, density 99.70%, 1 flipped, angle 2.66;
                                           // density 99.91% by one source face's map; 99.94%
                                           // and none flipped since the walls round the rims
                                           // of its plates count as created (uv.rim_faces 67; the
                                           // flipped one among them); max 2.37 since the
                                           // faces over 2 texels are re-cut last; 1.73 since
                                           // pieces meet at points a hair off an edge (5e-8 of
                                           // its length): the acceptance met.
                                           CutBounds{"broken_uv/sofa_raptor_8kp.obj", 0.001, 99.9, 2.0, 0.5, 2.0, 0.0},
                                           // sofa_head: max 90.8 texels (an ear whose surface stage 1
                                           // turned back took UVs 2.3 units off) before a chart's
                                           // closest host was preferred to a farther part of it
                                           // facing the query; measured 4.0, 0.003% broken
                                           // (1 face), density 99.26%, p99 0.40, angle 5.0;
                                           // since the re-cut tiles that face by the source
                                           // triangles under it, no broken face, max 2.2,
                                           // angle 1.83 (a piece of it); density 99.27% ->
                                           // 99.38% by one source face's map; 99.97% since
                                           // the wall round the neck's open rim counts as
                                           // created (uv.rim_faces 283, besides those the
                                           // 75-degree rule took; 179 of the 184 outside);
                                           // max 1.89 since its faces over 2 texels (over a
                                           // quad whose two triangles map differently) are
                                           // split last: the acceptance met.
                                           CutBounds{"anatomical_uv/sofa_head.obj", 0.001, 99.9, 1.5, 0.5, 2.0, 0.0},
                                           // The assimp spider (UVs outside [0, 1], 768^2): its
                                           // legs' creases cut (bend cuts), measured 0.005%
                                           // broken (12 of 265,128 faces; 0.42% before), p99
                                           // 0.74, max 5.5, density 98.03%, 20 flipped, smallest
                                           // angle 0.046 (the second cut's slivers); 2 broken
                                           // (0.0008%), max 4.4, 10 flipped (0.004%; 17 before)
                                           // since the re-cut runs again last and one source
                                           // face's map serves faces over jumps of the map and
                                           // flipped ones; density 98.05% -> 98.38% by one
                                           // source face's map; 98.84% with the walls round
                                           // its rims created (uv.rim_faces 737).
                                           CutBounds{"broken_uv/assimp_spider/spider.obj", 0.002, 98.7, 0.01, 1.0, 6.0, 0.01}),
                         [](const auto& info) { return ::simready::test::test_name_from_path(info.param.path); });

TEST(UVTransfer, MakehumanWithHelpersComesOutDisjointWithItsSkinMapped) {
  // 139 inter-penetrating parts: the body first, then tights, skirt and hair over it and 100+
  // joint helpers inside it. Every part that survives the subtractions must be simulation ready,
  // no two may touch, and the skin must keep its UVs.
  SIMREADY_REQUIRE_MODEL(path, "anatomical_uv/makehuman_base_with_helpers.obj");
  const nlohmann::json r = convert_uv(path, "cut");
  const auto& total = r["total"];
  EXPECT_TRUE(total["simulation_ready"].get<bool>());
  EXPECT_EQ(total["intersecting_pairs_between_parts"].get<std::size_t>(), 0u);
  EXPECT_EQ(total["parts"].get<std::size_t>(), 42u);  // the others vanish inside the body (warned)
  // The body is resampled once per voxel size of the parts it is subtracted from.
  EXPECT_GT(total["disjoint_subtractions"].get<std::size_t>(), 300u);
  EXPECT_LT(4 * total["disjoint_resamplings"].get<std::size_t>(), total["disjoint_subtractions"].get<std::size_t>());
  bool found_body = false;
  for (const auto& p : r["parts"]) {
    if (p["name"] != "body") continue;
    found_body = true;
    const auto& t = p["uv"]["fidelity"]["transferred"];
    EXPECT_GT(t["faces"].get<std::size_t>(), 40000u);
    // Measured: 0.049% broken (0.32% before the jumps inside a chart were cut), 99.56% of the
    // faces with density in [0.5, 2]; 0.002% (1 face) since faces over jumps of the map that the
    // cut left whole take one source face's map; density 99.86% since faces outside the band
    // take one source face's map where it serves.
    EXPECT_LT(t["broken_faces_percent"].get<double>(), 0.01);
    EXPECT_GT(t["density_ratio"]["inside_percent"].get<double>(), 99.7);
  }
  EXPECT_TRUE(found_body);
  // Where a cut meets itself, its second cut on the remesh is first made again avoiding its own
  // intersections, then the whole cut (folding snaps, needle collapses through a close sheet):
  // the hair (31 pairs at first) and the genital helper (57) verify cut again so. Every variant
  // kept is compared with island labelling: the hair's leaves 5 broken faces against 1129.
  std::size_t compared = 0, cut_again = 0;
  for (const auto& p : r["parts"]) {
    if (!p["uv"].contains("cut")) continue;
    const auto& cut = p["uv"]["cut"];
    const auto& fidelity = p["uv"]["fidelity"];
    const bool island = p["uv"].value("fallback", "") == "island";
    const std::size_t broken = fidelity["transferred"]["broken_faces"].get<std::size_t>();
    if (p["name"] == "body") {
      EXPECT_FALSE(island);
      EXPECT_TRUE(cut["remeshed"].get<bool>());
      ASSERT_TRUE(cut.contains("onto_source"));
      EXPECT_GT(cut["onto_source"]["points_moved"].get<std::size_t>(), 100u);
      EXPECT_LT(broken, 5u);  // 1 measured (25 before one source face's map served the faces over jumps)
    }
    if (p["name"] == "helper-skirt") {  // a thin sheet: 124 broken faces (1.11%) before a chart's
      EXPECT_FALSE(island);             // closest host was preferred to a farther part of it facing
      EXPECT_LT(broken, 12u);           // the query (the back of the sheet); 0 measured
    }
    const bool in_place_record = cut.contains("kept_in_place");
    const bool again_record = cut.contains("avoiding_intersections") && cut["avoiding_intersections"]["verified"].get<bool>();
    if (again_record) ++cut_again;
    if (!in_place_record && !again_record && !cut.contains("kept_unremeshed")) continue;
    const auto& k = in_place_record ? cut["kept_in_place"] : again_record ? cut["avoiding_intersections"] : cut["kept_unremeshed"];
    const std::size_t all_broken = broken + fidelity["created_surface"]["broken_faces"].get<std::size_t>();
    const std::size_t by_cut = k["broken_faces"].get<std::size_t>(), by_island = k["island_broken_faces"].get<std::size_t>();
    // The choice counts the faces the transfers flag (created surface only beyond two voxels);
    // the figures also count the faces turned away from the source as created. So the kept
    // variant's count lies between the figures' transferred and all broken faces.
    const std::size_t kept = island ? by_island : by_cut;
    EXPECT_LE(broken, kept) << p["name"];
    // A kept cut's points off the source then move onto it, and a cut made again is refined
    // first, which both only lower the errors.
    const bool moved = !island && cut.contains("onto_source") && !cut["onto_source"].contains("dropped");
    if (!moved && !again_record) {
      EXPECT_LE(kept, all_broken) << p["name"];
    }
    EXPECT_LE(kept, island ? by_cut : by_island) << p["name"];
    ++compared;
    if (p["name"] == "helper-hair") {
      EXPECT_TRUE(again_record);
      EXPECT_FALSE(island);
      EXPECT_LT(10 * by_cut, by_island);
    }
  }
  EXPECT_GE(cut_again, 2u);  // the hair and the genital helper
  EXPECT_GE(compared, 2u);
  // All parts: 0.035% broken (29 faces; 0.47%, 391 faces, before a chart's closest host was
  // preferred to a farther part of it facing the query, most of them on the backs of the hair's
  // cards, the tights and the skirt, thin sheets; 0.53% before the second cut was made again
  // avoiding its intersections; 3.80% in an earlier session). The
  // acceptance's 0% is not met; this bounds the current state.
  EXPECT_LT(transferred(r)["broken_faces_percent"].get<double>(), 0.1);
}

TEST(UVTransfer, KinkCutsHalveTheBrokenFacesOfTheSpidersPrismLeg) {
  // One leg of the assimp spider: a tapering heptagonal prism of 98 triangles whose seven faces
  // each take a seventh of its texture's width (768 texels), so the map bends by up to 220
  // texels per unit at every edge of the prism, where the output rounds it.
  SIMREADY_REQUIRE_MODEL(path, "broken_uv/assimp_spider/spider.obj");
  const Mesh leg = one_part(io::read_mesh(path), "Bein1Li");
  ASSERT_EQ(leg.num_faces(), 98u);
  auto broken = [&](double kink) {
    pipeline::ConvertOptions o;
    o.uv_kink_texels = kink;
    o.uv_source_kink_texels = 0;  // the kinks of the source's map cut before (0.68% broken without these)
    o.uv_bend_texels = 0;         // and its creases (see the next test)
    const nlohmann::json report = convert_report(leg, o);
    const auto& part = report["parts"][0];
    EXPECT_EQ(part["uv"]["cut"]["kink_cuts"].get<std::size_t>() > 0, kink > 0);
    // Without kinks the refinement's rounds come out over the budget even with the lowering
    // halved: they are made on the broken faces only and kept (687 -> 243 broken faces measured;
    // 410 with one round, before such a round could take three times the triangles).
    if (kink == 0) {
      const auto& refined = part["uv"]["cut"]["refined_uv"];
      EXPECT_GE(refined.value("broken_only_rounds", 0), 1) << refined.dump();
      EXPECT_LT(refined["broken_faces"].get<double>(), 0.8 * refined["first_broken_faces"].get<double>());
    }
    return ready_broken_percent(report, "kink " + std::to_string(kink));
  };
  const double without = broken(0), with = broken(1);
  // Measured: 1.09% without, 0.53% with (2.3% without before the round on the broken faces only
  // could take three times the triangles; 8.6% and 3.8% before that round; the tip, thinner
  // than four voxels, and the root keep most); 0.55% and 0.21% since the broken faces that one
  // source face's map serves take it.
  EXPECT_GT(without, 0.4);
  EXPECT_LT(with, 0.6 * without);
}

TEST(UVTransfer, BendCutsAlongTheSpidersPrismLegLeaveAFractionOfItsFacesBroken) {
  // The same leg: with --uv-bend its creases are cut like seams, so that the output has an edge
  // along each one and no triangle reaches over two faces of the prism whose maps differ.
  SIMREADY_REQUIRE_MODEL(path, "broken_uv/assimp_spider/spider.obj");
  const Mesh leg = one_part(io::read_mesh(path), "Bein1Li");
  std::vector<std::size_t> slits;
  auto broken = [&](double bend) {
    pipeline::ConvertOptions o;
    o.uv_bend_texels = bend;
    o.uv_source_kink_texels = 0;  // measured with them: 0.68% broken without bends, 0% with
    const nlohmann::json report = convert_report(leg, o);
    const auto& uv = report["parts"][0]["uv"];
    EXPECT_EQ(uv["source_bend_edges"].get<std::size_t>() > 0, bend > 0);
    slits.push_back(uv["source_slit_edges"].get<std::size_t>());
    const double percent = ready_broken_percent(report, "bend " + std::to_string(bend));
    if (bend > 0) {
      // Cut both ways, the cut along the creases kept, and both figures reported.
      const auto& both = uv["bend_cuts"];
      EXPECT_EQ(both["edges"].get<std::size_t>(), uv["source_bend_edges"].get<std::size_t>());
      EXPECT_TRUE(both["kept"].get<bool>()) << both.dump();
      EXPECT_DOUBLE_EQ(both["with"]["broken_faces_percent"].get<double>(), percent);
      EXPECT_GT(both["without"]["broken_faces_percent"].get<double>(), 2 * percent) << both.dump();
    }
    return percent;
  };
  EXPECT_EQ(pipeline::ConvertOptions{}.uv_bend_texels, 4.0);  // the default
  const double without = broken(0), with = broken(4);
  // Measured: 1.09% without, 0.40% with (2.3% without before the round on the broken faces
  // only could take three times the triangles); 0.55% and 0.16% since the broken faces that one
  // source face's map serves take it.
  EXPECT_EQ(slits[0], slits[1]) << "bends are counted apart from the source's slits";
  EXPECT_GT(without, 0.4);
  EXPECT_LT(with, 0.5 * without);
}

/// One tooth (OBJ group) of sofa_teeth converted at defaults (or \p voxel_size) with its 512^2
/// texture.
nlohmann::json convert_tooth(const std::string& path, const std::string& group, std::size_t faces, bool compare_uv_modes,
                             double voxel_size = 0) {
  const Mesh tooth = one_part(io::read_mesh(path), group);
  EXPECT_EQ(tooth.num_faces(), faces);
  pipeline::ConvertOptions o;
  o.compare_uv_modes = compare_uv_modes;
  o.voxel_size = voxel_size;
  o.texture = (fs::path(path).parent_path() / "sofa_teeth_color.png").string();  // its mtllib is not shipped
  const auto result = pipeline::convert(tooth, o);
  for (const auto& f : result.failures) ADD_FAILURE() << f;
  EXPECT_TRUE(result.report["total"]["simulation_ready"].get<bool>());
  EXPECT_EQ(result.report["parts"][0]["uv"]["source_sheets"].get<std::size_t>(), faces);
  return result.report;
}

TEST(UVTransfer, ToothWhoseEveryTriangleIsItsOwnChartIsCutAlongEveryEdgeOfItsSource) {
  // One tooth of sofa_teeth: 472 triangles, each its own chart of half a texel at the texture's
  // 512^2 (a colour per face). Island labelling can give each output triangle one source
  // triangle's colour only; the cut splits the output along every source edge, so that each
  // output triangle lies over one source triangle.
  SIMREADY_REQUIRE_MODEL(path, "anatomical_uv/sofa_teeth.obj");
  const nlohmann::json r = convert_tooth(path, "Group56", 472, true);
  const auto& part = r["parts"][0];
  EXPECT_FALSE(part["uv"].contains("fallback"));
  const auto& t = transferred(r);
  // Measured: no broken face of 17555, p99 0.004 texel, max 0.14 (2 broken faces, max 196
  // texels, before the faces reaching off their chart at a seam point were cut along the seam);
  // island labelling on the same surface: 24% broken, p99 216 texels.
  EXPECT_EQ(t["broken_faces"].get<std::size_t>(), 0u);
  EXPECT_LT(t["texels"]["p99"].get<double>(), 0.05);
  EXPECT_LT(t["texels"]["max"].get<double>(), 2.0);
  const auto& off_chart = part["uv"]["cut"]["off_chart"];
  EXPECT_GT(off_chart["split_faces"].get<std::size_t>(), 0u);
  EXPECT_LT(off_chart["broken_faces"]["after"].get<std::size_t>(), off_chart["broken_faces"]["before"].get<std::size_t>());
  EXPECT_GT(r["total"]["uv_comparison"]["island"]["transferred"]["broken_faces_percent"].get<double>(), 10.0);
}

TEST(UVTransfer, ToothFacesReachingOffTheirChartAtTwoCornersAreCutAlongTheSeam) {
  // Another tooth, where a face of the cut lies in a neighbouring chart at two of its corners
  // (where seams converge: every vertex of the source is a junction). Measured: no broken face
  // of 15,860, max 0.15 texel (1 broken face, 50 texels, before such faces were cut).
  SIMREADY_REQUIRE_MODEL(path, "anatomical_uv/sofa_teeth.obj");
  const nlohmann::json r = convert_tooth(path, "Group44", 603, false);
  const auto& t = transferred(r);
  EXPECT_EQ(t["broken_faces"].get<std::size_t>(), 0u);
  EXPECT_LT(t["texels"]["max"].get<double>(), 2.0);
  EXPECT_GT(r["parts"][0]["uv"]["cut"]["off_chart"]["split_faces"].get<std::size_t>(), 0u);
}

TEST(UVTransfer, ToothFaceKnownBrokenWithCornersJustOffItsChartIsCutAlongTheSeam) {
  // A third tooth, where a face of the cut reaches over a seam at two corners by less than the
  // stray distance (0.19 and 0.296 voxel), too little to tell from the faces at seam points that
  // are right, but the face is broken (43 texels): as a known broken face it is cut. Measured: no
  // broken face of 20,974, max 0.39 texel (1 broken face, 43 texels, before).
  SIMREADY_REQUIRE_MODEL(path, "anatomical_uv/sofa_teeth.obj");
  const nlohmann::json r = convert_tooth(path, "Group45", 603, false);
  const auto& t = transferred(r);
  EXPECT_EQ(t["broken_faces"].get<std::size_t>(), 0u);
  EXPECT_LT(t["texels"]["max"].get<double>(), 2.0);
  EXPECT_GT(r["parts"][0]["uv"]["cut"]["off_chart"]["split_faces"].get<std::size_t>(), 0u);
}

TEST(UVTransfer, ToothFacesOverThreeChartsAreRecutByTheSourceTrianglesUnderThem) {
  // A fourth tooth, at the voxel the whole model gives it (the model's longest side / 4 / 256),
  // where the steps before left two faces over three charts or more (the cut's bisection and the
  // off-chart split each see two at a time): re-cut by the source triangles under them, none was
  // left broken (1 broken face, 138 texels, before the re-cut; no broken face of 22,666 after,
  // max 0.10). Since each face's samples are its own, the steps before leave none broken at the
  // figures' samples (the re-cut skipped, max 0.08 of 23,476 faces).
  SIMREADY_REQUIRE_MODEL(path, "anatomical_uv/sofa_teeth.obj");
  const nlohmann::json r = convert_tooth(path, "Group36", 648, false, 0.0035216730859375);
  const auto& t = transferred(r);
  EXPECT_EQ(t["broken_faces"].get<std::size_t>(), 0u);
  EXPECT_LT(t["texels"]["max"].get<double>(), 2.0);
  const auto& cut = r["parts"][0]["uv"]["cut"];
  const auto& recut = cut["recut"];
  if (recut.contains("skipped")) {
    EXPECT_EQ(recut["skipped"].get<std::string>(), "no face broken") << recut.dump();
  } else {
    EXPECT_GT(recut.value("recut_faces", std::size_t{0}), 0u) << recut.dump();
    EXPECT_LT(recut["broken_faces"]["after"].get<std::size_t>(), recut["broken_faces"]["before"].get<std::size_t>());
  }
}

TEST(UVTransfer, ContactFacesTheDisjointCutMadeAreCreatedSurfaceEvenNearTheSource) {
  // Two unit cubes, the second overlapping the first by 0.01 (under a voxel of 1/64): the
  // second's face inside the first is cut back to the clearance, 1.7 voxels from its source
  // face, near enough to count as transferred by distance. It is contact surface the cut made;
  // the first cube, which nothing cut, has none.
  Mesh m = cube_with_six_charts();
  m.part_names = {"first", "second"};
  const std::size_t faces = m.num_faces(), points = m.points.size();
  for (std::size_t i = 0; i < points; ++i) m.points.push_back(m.points[i] + Vec3(0.99, 0, 0));
  for (std::size_t f = 0; f < faces; ++f) {
    Index q[3], uv[3];
    for (int k = 0; k < 3; ++k) {
      q[k] = m.corner_point[m.face_begin(f) + k] + static_cast<Index>(points);
      uv[k] = m.corner_uv[m.face_begin(f) + k];
    }
    m.add_face(q, uv, 3, 1, kNone);
  }
  pipeline::ConvertOptions o;
  o.resolution = 64;
  const auto result = pipeline::convert(m, o);
  for (const auto& f : result.failures) ADD_FAILURE() << f;
  const auto& r = result.report;
  ASSERT_EQ(r["parts"].size(), 2u);
  EXPECT_EQ(r["total"]["intersecting_pairs_between_parts"].get<std::size_t>(), 0u);
  const auto& first = r["parts"][0]["uv"];
  const auto& second = r["parts"][1]["uv"];
  EXPECT_EQ(first["contact_faces"].get<std::size_t>(), 0u);
  const std::size_t contact = second["contact_faces"].get<std::size_t>();
  EXPECT_GT(contact, 0u);
  EXPECT_GE(second["fidelity"]["created_surface"]["faces"].get<std::size_t>(), contact);
  // The contact face is the second cube's whole face at x = 1 + clearance, a sixth of its area,
  // remeshed finer next to the first cube (measured: 2134 of its 10270 faces).
  const std::size_t all = contact + second["fidelity"]["transferred"]["faces"].get<std::size_t>();
  EXPECT_GT(contact * 10, all);
  EXPECT_LT(contact * 3, all);
}

TEST(UVTransfer, TongueSlitsAreSeparatedIntoSheets) {
  // The tongue's only island is mirrored and its 70 seam edges are slits: they must be cut too.
  SIMREADY_REQUIRE_MODEL(path, "anatomical_uv/sofa_tongue.obj");
  const Mesh tri = triangulate(io::read_mesh(path));
  const uv::SourceAtlas atlas(tri, {});
  EXPECT_EQ(atlas.num_islands(), 1u);
  EXPECT_EQ(atlas.slit_edges(), 70u);
  EXPECT_GE(atlas.num_charts(), 2u);
  EXPECT_EQ(atlas.unseparated_slit_edges(), 0u);
}

TEST(UVTransfer, WrapSeamsClosedIntoLoopsAreSeparatedAndCut) {
  const Mesh torus = torus_with_wrap_seams(64, 32);
  const uv::SourceAtlas atlas(torus, {});
  EXPECT_EQ(atlas.num_islands(), 1u);
  EXPECT_EQ(atlas.slit_edges(), 64u + 32u);
  EXPECT_EQ(atlas.extension_edges(), 0u);  // no slit end to extend from
  EXPECT_EQ(atlas.unseparated_slit_edges(), 0u);
  EXPECT_GE(atlas.num_charts(), 2u);
  // End to end: without the split every triangle across a wrap seam interpolates u (or v) from
  // ~0 to ~1, hundreds of texels wide.
  pipeline::ConvertOptions o;
  o.uv_transfer = "cut";
  const auto result = pipeline::convert(torus, o);
  for (const auto& f : result.failures) ADD_FAILURE() << f;
  const auto& c = transferred(result.report);
  EXPECT_TRUE(result.report["total"]["simulation_ready"].get<bool>());
  EXPECT_GT(c["faces"].get<std::size_t>(), 1000u);
  EXPECT_EQ(c["broken_faces"].get<std::size_t>(), 0u);
  EXPECT_LT(c["texels"]["max"].get<double>(), 4.0);
  EXPECT_EQ(c["flipped_faces"].get<std::size_t>(), 0u);
}

TEST(UVTransfer, CliWritesPerCornerUVsAndAReachableMaterialLibrary) {
  const fs::path dir = scratch_dir();
  const std::string example = std::string(SIMREADY_EXAMPLES_DIR) + "/capsules.obj";
  const std::string out = (dir / "out.obj").string(), report = (dir / "r.json").string();
  auto r = run_cli("convert '" + example + "' -o '" + out + "' --report '" + report + "' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Mesh result = io::read_mesh(out);
  EXPECT_FALSE(result.uvs.empty());
  std::size_t with_uv = 0;
  for (std::size_t f = 0; f < result.num_faces(); ++f) with_uv += result.face_has_uv(f);
  EXPECT_EQ(with_uv, result.num_faces());
  ASSERT_FALSE(result.material_libraries.empty());
  EXPECT_TRUE(fs::exists(dir / result.material_libraries.front())) << result.material_libraries.front();
  std::ifstream in(report);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["parts"][0]["uv"]["mode"], "cut");
  EXPECT_TRUE(j["total"].contains("uv_fidelity"));
  // A mode that does not exist is a usage error, and nothing is written.
  const std::string out2 = (dir / "out2.obj").string();
  r = run_cli("convert '" + example + "' -o '" + out2 + "' --uv-transfer blender");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_FALSE(fs::exists(out2));
}

/// A plate 0.02 thick (top z = 0.01, bottom z = -0.01) whose one chart wraps its rim at x = 1:
/// the top maps to u = 0.05 + 0.4 x, the rim (0.02 wide) to a strip 0.1 wide, the bottom to
/// u = 0.55 + 0.4 (1 - x); v = 0.05 + 0.9 y.
constexpr double kPlateHalfThickness = 0.01;
Mesh thin_plate() {
  constexpr double h = kPlateHalfThickness;
  Mesh m;
  m.part_names = {"plate"};
  auto add_point = [&](double x, double y, double z, double u) {
    m.points.emplace_back(x, y, z);
    m.uvs.emplace_back(u, 0.05 + 0.9 * y);
    return static_cast<Index>(m.points.size() - 1);
  };
  Index top[3][2], bottom[3][2];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) {
      top[i][j] = add_point(0.5 * i, j, h, 0.05 + 0.4 * (0.5 * i));
      bottom[i][j] = add_point(0.5 * i, j, -h, 0.55 + 0.4 * (1 - 0.5 * i));
    }
  auto face = [&](Index a, Index b, Index c) {
    const Index f[3] = {a, b, c};
    m.add_face(f, f, 3, 0, kNone);
  };
  for (int i = 0; i < 2; ++i) {
    face(top[i][0], top[i + 1][0], top[i + 1][1]);
    face(top[i][0], top[i + 1][1], top[i][1]);
    face(bottom[i][0], bottom[i + 1][1], bottom[i + 1][0]);
    face(bottom[i][0], bottom[i][1], bottom[i + 1][1]);
  }
  face(top[2][0], bottom[2][0], bottom[2][1]);
  face(top[2][0], bottom[2][1], top[2][1]);
  return m;
}
Vec2 plate_top_uv(const Vec3& x) { return {0.05 + 0.4 * x.x(), 0.05 + 0.9 * x.y()}; }
Vec2 plate_bottom_uv(const Vec3& x) { return {0.55 + 0.4 * (1 - x.x()), 0.05 + 0.9 * x.y()}; }

TEST(SourceFaceMaps, AFaceOverTheRimOfAThinPlateTakesTheMapOfTheSideItsInsideLiesOver) {
  // The thin plate. A face where the level set rounded the rim (turned 30 degrees from the top)
  // has two corners over the top and one just past the plate's middle, projected onto the
  // bottom: interpolated between them its inside runs ~18 texels off (broken). Its corners lie
  // within the match tolerance of the top too, so the top's map serves the whole face: it takes
  // that (the bottom, seen from its back, would turn it over), and the edge it shares with a
  // neighbour that keeps the bottom's UV at the far corner becomes a seam.
  const Mesh m = thin_plate();
  const uv::SourceAtlas atlas(m, {});
  ASSERT_EQ(atlas.num_charts(), 1u);
  metrics::UVFidelityOptions fo;
  fo.texture_width = fo.texture_height = 1024;
  fo.match_tolerance = 0.01;  // a quarter of a 0.04 voxel
  // The rounded rim: the plane 0.5 (x - 0.985) + 0.87 z = 0.
  auto on_rim = [](double x, double y) { return Vec3(x, y, -0.5 / 0.87 * (x - 0.985)); };
  const Vec3 a = on_rim(0.975, 0.50), c = on_rim(0.982, 0.52), b = on_rim(0.990, 0.51), d = on_rim(0.975, 0.54),
             e = on_rim(0.978, 0.47);
  uv::UVSurface target;
  target.points = {a, b, c, d, e};
  target.triangles = {{0, 1, 2}, {0, 2, 3}, {1, 0, 4}};
  ASSERT_GT((b - a).cross(c - a).z(), 0);  // faces up and out, as the rounded rim does
  // The corners' UVs as the transfer gives them: b's from the bottom, the side its closest point is on.
  ASSERT_EQ(atlas.normal(atlas.locate(b).triangle).z(), -1.0);
  auto transferred = [&](Index v) {
    const Vec3& x = target.points[v];
    return v == 1 ? plate_bottom_uv(x) : plate_top_uv(x);
  };
  for (const Triangle& f : target.triangles) target.uvs.push_back({transferred(f[0]), transferred(f[1]), transferred(f[2])});
  target.chart = {0, 0, 0};
  target.created = {0, 0, 0};
  const metrics::UVFidelity before = metrics::measure_uv_fidelity(atlas, target, fo);
  EXPECT_GT(before.faces[0].max_error, 15.0);  // broken: over fo.broken_texels (4)
  EXPECT_LT(before.faces[1].max_error, 0.5);  // wholly over the top
  const uv::FaceUVError error = [&](Index t, const std::array<Vec2, 3>& uvs) {
    const Triangle& f = target.triangles[t];
    const Vec3 n = (target.points[f[1]] - target.points[f[0]]).cross(target.points[f[2]] - target.points[f[0]]).normalized();
    double worst = 0;
    for (const Vec3& w : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(1. / 3, 1. / 3, 1. / 3)})
      worst = std::max(worst, metrics::sample_error(atlas, w[0] * target.points[f[0]] + w[1] * target.points[f[1]] +
                                                             w[2] * target.points[f[2]],
                                                    n, w[0] * uvs[0] + w[1] * uvs[1] + w[2] * uvs[2], fo));
    return worst;
  };
  const uv::UVSurface unchanged = target;
  EXPECT_EQ(uv::take_best_source_face_maps(atlas, target, {0, 1}, error), std::vector<Index>{0});
  for (int k = 0; k < 3; ++k) {
    const Vec3& x = target.points[target.triangles[0][k]];
    EXPECT_NEAR(target.uvs[0][k].x(), 0.05 + 0.4 * x.x(), 1e-12) << k;
    EXPECT_NEAR(target.uvs[0][k].y(), 0.05 + 0.9 * x.y(), 1e-12) << k;
  }
  EXPECT_EQ(target.uvs[1], unchanged.uvs[1]);
  EXPECT_EQ(target.uvs[2], unchanged.uvs[2]);
  const metrics::UVFidelity after = metrics::measure_uv_fidelity(atlas, target, fo);
  EXPECT_LT(after.faces[0].max_error, 0.5);
  EXPECT_FALSE(after.faces[0].flipped);
  // b's UV now differs between the face and the one across a -> b (which kept the bottom's):
  // that edge is a seam of the output, the one across a -> c (the top's UVs on both) is not.
  EXPECT_EQ(target.seam_edges, (std::vector<std::pair<Index, Index>>{{0, 1}}));
}

TEST(Recut, AFaceOverTheRimOfAThinPlateIsCutWhereItsClosestPointsChangeSides) {
  // The thin plate, and a face steeper over its rim (turned 70 degrees from the top, 110 from
  // the bottom: a face the figures match against both) from a corner on the top to one on the
  // bottom, its UVs each side's own at its corners: ~19 texels off in its middle, where it is
  // 0.01 from both. Cut by its closest points, its part nearer the top takes the top's map and
  // the part nearer the bottom the bottom's, exactly (the figures find no error); the faces
  // across the two edges the cut crosses are split at its points, keeping their UVs.
  const uv::SourceAtlas atlas(thin_plate(), {});
  metrics::UVFidelityOptions fo;
  fo.texture_width = fo.texture_height = 1024;
  fo.match_tolerance = 0.01;
  const Vec3 normal = Vec3(0.94, 0, 0.34).normalized();
  auto on_rim = [&](double x, double y) { return Vec3(x, y, -normal.x() / normal.z() * (x - 0.985)); };
  uv::UVSurface target;
  target.points = {on_rim(0.9815, 0.50), on_rim(0.9885, 0.51), on_rim(0.983, 0.52), on_rim(0.980, 0.54), on_rim(0.985, 0.48),
                   on_rim(0.989, 0.535)};
  target.triangles = {{0, 1, 2}, {0, 2, 3}, {1, 0, 4}, {2, 1, 5}};
  for (const Triangle& f : target.triangles) {
    const Vec3& p0 = target.points[f[0]];
    ASSERT_GT((target.points[f[1]] - p0).cross(target.points[f[2]] - p0).dot(normal), 0);  // one way round
  }
  auto corner_uv = [&](Index v) {
    const Vec3& x = target.points[v];
    return x.z() < 0 ? plate_bottom_uv(x) : plate_top_uv(x);
  };
  for (const Triangle& f : target.triangles) target.uvs.push_back({corner_uv(f[0]), corner_uv(f[1]), corner_uv(f[2])});
  ASSERT_LT(target.points[1].z(), 0);
  target.chart.assign(4, 0);
  target.created.assign(4, 0);
  const metrics::UVFidelity before = metrics::measure_uv_fidelity(atlas, target, fo);
  EXPECT_GT(before.faces[0].max_error, 15.0);
  uv::RecutOptions ro;
  ro.tolerance = 0.04;
  ro.max_turn_degrees = 80;
  ro.closest_point_pieces = false;
  uv::UVSurface projected = target;
  const uv::RecutResult by_projection = uv::recut_faces(atlas, projected, {0}, ro);
  ro.closest_point_pieces = true;
  // Tried by its closest points first (as the pipeline tries a face whose projected pieces came
  // out broken).
  const uv::RecutResult r = uv::recut_faces(atlas, target, {0}, ro, {0});
  EXPECT_EQ(r.faces, 1u);
  EXPECT_EQ(r.closest_point, 1u);
  EXPECT_EQ(r.neighbours, 2u);
  const metrics::UVFidelity after = metrics::measure_uv_fidelity(atlas, target, fo);
  std::size_t pieces = 0, over_top = 0;
  for (std::size_t t = 0; t < target.triangles.size(); ++t) {
    if (r.origin[t] != 0 || r.split_across[t]) continue;
    ++pieces;
    EXPECT_LT(after.faces[t].max_error, 0.01) << t;
    EXPECT_FALSE(after.faces[t].flipped) << t;
    const Triangle& f = target.triangles[t];
    const Vec3 middle = (target.points[f[0]] + target.points[f[1]] + target.points[f[2]]) / 3.0;
    const bool top = middle.z() > 0;
    over_top += top;
    for (int k = 0; k < 3; ++k) {
      const Vec3& x = target.points[f[k]];
      EXPECT_LT((target.uvs[t][k] - (top ? plate_top_uv(x) : plate_bottom_uv(x))).norm(), 1e-9) << t << " " << k;
      EXPECT_LT(std::abs(x.dot(normal) - on_rim(0.985, 0).dot(normal)), 1e-12);  // on the face's plane
    }
  }
  EXPECT_GE(pieces, 2u);
  EXPECT_GE(over_top, 1u);
  EXPECT_LT(over_top, pieces);
  // Projected along the face's normal, the source under it is what it is turned 70 degrees
  // from: pieces far off.
  EXPECT_EQ(by_projection.faces, 1u);
  EXPECT_EQ(by_projection.closest_point, 0u);
  EXPECT_GT(metrics::measure_uv_fidelity(atlas, projected, fo).transferred.max, 20.0);
}
