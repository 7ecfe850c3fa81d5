// The visual report (--report-dir): the rasterizer and images it is made of, the report on the
// example model, and the page opened in a real browser (headless Chromium).
#include "simready/io/read_mesh.hpp"
#include "simready/pipeline/convert.hpp"
#include "simready/report/image.hpp"
#include "simready/report/render.hpp"
#include "simready/report/visual_report.hpp"
#include "simready/error.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <regex>

namespace fs = std::filesystem;
using namespace simready;
using namespace simready::report;
using simready::test::read_text;
using simready::test::run_cli;
using simready::test::scratch_dir;

namespace {

const std::string kExample = std::string(SIMREADY_EXAMPLES_DIR) + "/capsules.obj";

std::size_t count_pixels(const Image& image, const std::function<bool(Rgb)>& pred) {
  std::size_t n = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) n += pred(image.at(x, y));
  return n;
}

bool near(Rgb a, Rgb b, int tolerance) {
  return std::abs(a.r - b.r) <= tolerance && std::abs(a.g - b.g) <= tolerance && std::abs(a.b - b.b) <= tolerance;
}

/// Pixels coloured as a UV error of about 4.5 texels or more by the report's colour map (viridis
/// of log2(1 + e) / log2(17)): from there on the map is greener than blue. White background,
/// grey (no UVs), pink (created surface) and the red seam lines all fail the test; lighting
/// scales a colour and keeps its ratios.
std::size_t pixels_showing_broken_faces(const Image& image) {
  return count_pixels(image, [](Rgb c) { return c.g > 60 && c.b < 0.9 * c.g && c.r < c.g + 30; });
}

}  // namespace

TEST(Raster, NearerTriangleWinsAndCoverageMatchesArea) {
  // A far square (depth 5) and a near triangle (depth 1) over its lower-left half.
  std::vector<std::array<Vec3, 3>> screen = {{Vec3(10, 10, 5), Vec3(90, 10, 5), Vec3(90, 90, 5)},
                                             {Vec3(10, 10, 5), Vec3(90, 90, 5), Vec3(10, 90, 5)},
                                             {Vec3(10, 10, 1), Vec3(90, 90, 1), Vec3(10, 90, 1)}};
  const Fragments f = rasterize(screen, 100, 100);
  std::size_t covered = 0, near_face = 0;
  for (std::size_t i = 0; i < f.face.size(); ++i) {
    covered += f.face[i] != kNone;
    near_face += f.face[i] == 2;
  }
  EXPECT_NEAR(static_cast<double>(covered), 80.0 * 80.0, 2 * 80.0 + 1);  // the square, up to its outline
  EXPECT_NEAR(static_cast<double>(near_face), 80.0 * 80.0 / 2, 80.0 + 1);
  EXPECT_EQ(f.face[5 * 100 + 5], kNone);             // background
  EXPECT_EQ(f.face[80 * 100 + 20], 2u);              // lower left: the near triangle
  EXPECT_EQ(f.face[20 * 100 + 80], 0u);              // upper right: the far square's first half
  // Barycentric coordinates reproduce the pixel centre, and the edge distance is in pixels.
  const std::size_t i = 50 * 100 + 30;
  ASSERT_EQ(f.face[i], 2u);
  const auto& w = f.barycentric[i];
  const Vec3 p = w[0] * screen[2][0] + w[1] * screen[2][1] + w[2] * screen[2][2];
  EXPECT_NEAR(p.x(), 30.5, 1e-4);
  EXPECT_NEAR(p.y(), 50.5, 1e-4);
  EXPECT_NEAR(f.edge_distance(i, 2), 30.5 - 10, 1e-3);  // edge 2: corners (10,90) -> (10,10), the line x = 10
}

TEST(Raster, CameraFitsThePointsAndLooksAlongMinusZ) {
  const std::vector<Vec3> points = {Vec3(-2, -1, 0), Vec3(2, 1, 0), Vec3(0, 0, 3)};
  const Camera c = look_at_points(points, 0, 0, 200, 100, 0.0);
  EXPECT_NEAR(c.project(Vec3(-2, 0, 0)).x(), 0.0, 1e-9);
  EXPECT_NEAR(c.project(Vec3(2, 0, 0)).x(), 200.0, 1e-9);
  EXPECT_NEAR(c.project(Vec3(0, 1, 0)).y(), 0.0, 1e-9);  // +y up is the top row
  EXPECT_LT(c.project(Vec3(0, 0, 3)).z(), c.project(Vec3(0, 0, 0)).z());  // +z is nearer
}

TEST(Images, PngRoundTripBilinearWrapAndBadFiles) {
  const fs::path dir = scratch_dir();
  Image image(4, 2, {10, 20, 30});
  image.set(3, 1, {200, 100, 0});
  write_png(image, (dir / "a.png").string());
  const Image back = read_image((dir / "a.png").string());
  ASSERT_EQ(back.width, 4);
  ASSERT_EQ(back.height, 2);
  EXPECT_EQ(back.pixels, image.pixels);
  // v up: the bottom-right texel (3, 1) is at u = 7/8, v = 1/4, and repeats every UV unit.
  EXPECT_EQ(sample_bilinear(back, 7.0 / 8, 1.0 / 4), (Rgb{200, 100, 0}));
  EXPECT_EQ(sample_bilinear(back, 7.0 / 8 - 3, 1.0 / 4 + 2), (Rgb{200, 100, 0}));
  EXPECT_EQ(sample_bilinear(back, 1.0 / 8, 3.0 / 4), (Rgb{10, 20, 30}));
  const std::string text = simready::test::write_text(dir / "not.png", "not an image");
  try {
    read_image(text);
    FAIL() << "a text file decoded as an image";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not.png"), std::string::npos) << e.what();
  }
  EXPECT_THROW(prepare_report_dir((dir / "not.png" / "report").string()), InputError);
}

/// The example converted (coarse voxels, for time) and its report: every image is there, the
/// renders show the model's texture, and the UV error pictures tell `nearest` from `cut`.
TEST(VisualReport, ExampleReportShowsTheTextureAndTellsTheModesApart) {
  const fs::path dir = scratch_dir();
  const Mesh source = io::read_mesh(kExample);
  std::map<std::string, std::size_t> bright;
  for (const std::string mode : {"cut", "nearest"}) {
    pipeline::ConvertOptions o;
    o.resolution = 128;
    o.uv_transfer = mode;
    const pipeline::ConvertResult result = pipeline::convert(source, o);
    ASSERT_EQ(result.figures.face_uv_error.size(), result.output.num_faces());
    ASSERT_EQ(result.figures.point_distance.size(), result.output.points.size());
    const fs::path out = dir / mode;
    VisualReportOptions vo;
    vo.input = kExample;
    const int images = write_visual_report(out.string(), source, result, vo);
    EXPECT_EQ(images, 2 * 10);  // two parts, eight views and two UV layouts each
    const std::string html = read_text(out / "index.html");
    for (const std::string name : {"capsule_a", "capsule_b"}) EXPECT_NE(html.find("part " + name), std::string::npos);
    std::size_t referenced = 0;
    const std::regex img("<img src=\"([^\"]+)\"");
    for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator(); ++it, ++referenced)
      EXPECT_TRUE(fs::exists(out / (*it)[1].str())) << (*it)[1].str();
    EXPECT_EQ(referenced, static_cast<std::size_t>(images));

    const Image textured = read_image((out / "images/p0_output_front.png").string());
    EXPECT_EQ(textured.width, vo.view_size);
    // The checker's two colours (lit or not) cover much of the picture: the texture came through.
    const Image texture = read_image(std::string(SIMREADY_EXAMPLES_DIR) + "/capsules_checker.png");
    const Rgb a = texture.at(0, 0), b = texture.at(texture.width / 8, 0);
    ASSERT_FALSE(a == b);
    const auto hue_like = [](Rgb c, Rgb ref) {
      // Same colour up to the lighting factor.
      const double s = (c.r + c.g + c.b + 1.0) / (ref.r + ref.g + ref.b + 1.0);
      return near(c, scaled(ref, s), 24);
    };
    const std::size_t pa = count_pixels(textured, [&](Rgb c) { return hue_like(c, a); });
    const std::size_t pb = count_pixels(textured, [&](Rgb c) { return hue_like(c, b); });
    const std::size_t area = count_pixels(textured, [](Rgb c) { return !(c == Rgb{255, 255, 255}); });
    EXPECT_GT(area, textured.width * textured.height / 10);
    EXPECT_GT(pa, area / 5) << mode;
    EXPECT_GT(pb, area / 5) << mode;
    for (const char* view : {"front", "back"})
      bright[mode] += pixels_showing_broken_faces(read_image((out / "images" / (std::string("p0_uverror_") + view + ".png")).string()));
    const Image layout = read_image((out / "images/p0_uvlayout_error.png").string());
    EXPECT_EQ(layout.width, vo.uv_size);
  }
  // nearest smears every triangle straddling the wrap-around seam: far more of the picture shows errors.
  EXPECT_GT(bright["nearest"], 3 * bright["cut"] + 20) << "cut " << bright["cut"] << ", nearest " << bright["nearest"];
}

/// The page in a real browser: headless Chromium loads it, every image decodes, no script or
/// resource error, and a screenshot shows the page.
TEST(VisualReport, OpensInHeadlessChromiumWithoutErrors) {
  if (std::system("command -v chromium >/dev/null 2>&1") != 0)
    FAIL() << "chromium is not installed (scripts/install-deps.sh installs it)";
  const fs::path dir = scratch_dir();
  const fs::path report = dir / "report";
  const auto r = run_cli("convert '" + kExample + "' -o '" + (dir / "out.obj").string() + "' --resolution 96 --report-dir '" +
                         report.string() + "' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("index.html"), std::string::npos) << r.err;
  const std::string url = "file://" + fs::absolute(report / "index.html").string();
  const std::string browser = "timeout 120 chromium --headless --no-sandbox --disable-gpu --no-first-run "
                              "--user-data-dir='" + (dir / "profile").string() + "' --enable-logging=stderr --v=0 ";
  const std::string dom = (dir / "dom.html").string(), log = (dir / "chromium.log").string();
  ASSERT_EQ(std::system((browser + "--dump-dom '" + url + "' >'" + dom + "' 2>'" + log + "'").c_str()), 0) << read_text(log);
  const std::string page = read_text(dom);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(page, m, std::regex("data-images=\"(\\d+)\""))) << page.substr(0, 400);
  const int images = std::stoi(m[1]);
  EXPECT_EQ(images, 20);
  ASSERT_TRUE(std::regex_search(page, m, std::regex("data-images-loaded=\"(\\d+)\"")));
  EXPECT_EQ(std::stoi(m[1]), images) << "images that did not load";
  ASSERT_TRUE(std::regex_search(page, m, std::regex("data-errors=\"(\\d+)\"")));
  EXPECT_EQ(std::stoi(m[1]), 0);
  EXPECT_EQ(read_text(log).find(":CONSOLE"), std::string::npos) << "console messages:\n" << read_text(log);

  const std::string shot = (dir / "shot.png").string();
  ASSERT_EQ(std::system((browser + "--window-size=1400,1600 --screenshot='" + shot + "' '" + url + "' >/dev/null 2>>'" + log + "'").c_str()), 0);
  const Image screenshot = read_image(shot);
  EXPECT_EQ(screenshot.width, 1400);
  // Not a blank page: the renders put many non-white pixels in it.
  EXPECT_GT(count_pixels(screenshot, [](Rgb c) { return c.r + c.g + c.b < 600; }), 50000u);
}

TEST(VisualReport, UnwritableReportDirIsABadInputBeforeAnyWork) {
  const fs::path dir = scratch_dir();
  const std::string file = simready::test::write_text(dir / "plain-file", "x");
  const std::string out = (dir / "out.obj").string();
  const auto r = run_cli("convert '" + kExample + "' -o '" + out + "' --report-dir '" + file + "/report' -q");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("plain-file/report"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // A --texture that is not an image is named, before any work.
  const auto t = run_cli("convert '" + kExample + "' -o '" + out + "' --texture '" + file + "' -q");
  EXPECT_EQ(t.exit_code, 2) << t.err;
  EXPECT_NE(t.err.find("plain-file"), std::string::npos) << t.err;
  EXPECT_FALSE(fs::exists(out));
}

/// A model whose materials name no texture, with --texture: the report shows that image.
TEST(VisualReport, TextureOptionIsShownWhereTheMaterialsNameNone) {
  const fs::path dir = scratch_dir();
  // The example without its material library: no texture of its own.
  std::string obj = read_text(kExample);
  const std::size_t at = obj.find("mtllib");
  ASSERT_NE(at, std::string::npos);
  obj.erase(at, obj.find('\n', at) - at);
  const std::string input = simready::test::write_text(dir / "bare.obj", obj);
  const Mesh source = io::read_mesh(input);
  pipeline::ConvertOptions o;
  o.resolution = 64;
  const pipeline::ConvertResult result = pipeline::convert(source, o);
  VisualReportOptions vo;
  vo.texture = std::string(SIMREADY_EXAMPLES_DIR) + "/capsules_checker.png";
  write_visual_report((dir / "with").string(), source, result, vo);
  write_visual_report((dir / "without").string(), source, result, {});
  EXPECT_NE(read_text(dir / "with" / "index.html").find("--texture"), std::string::npos);
  // The example's checker is blue and yellow; the built-in one is neither.
  const auto bluish = [](const Image& im) {
    return count_pixels(im, [](Rgb c) { return c.b > 2 * c.r + 20 && c.b > 2 * c.g + 20; });
  };
  const std::size_t with = bluish(read_image((dir / "with/images/p0_output_front.png").string()));
  const std::size_t without = bluish(read_image((dir / "without/images/p0_output_front.png").string()));
  EXPECT_GT(with, 10 * without + 100) << with << " vs " << without;
}
