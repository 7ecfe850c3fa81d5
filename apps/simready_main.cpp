// The simready command-line tool: a thin front end over the library.
// Exit codes: 0 done, 2 bad input or usage (message names the file and the problem), 1 internal failure.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"
#include "simready/io/write_mesh.hpp"
#include "simready/mesh/inspect.hpp"
#include "simready/pipeline/convert.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <cmath>
#include <exception>
#include <fstream>
#include <iostream>
#include <filesystem>
#include <memory>
#include <new>

namespace {

constexpr int kExitOk = 0;
constexpr int kExitInternal = 1;
constexpr int kExitBadInput = 2;

std::string dump_json(const nlohmann::json& j, int indent) {
  // Names come from the file and need not be valid UTF-8: replace bad bytes rather than fail.
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

simready::Mesh read_input(const std::string& path) {
  simready::io::Warnings warnings;
  simready::Mesh mesh = simready::io::read_mesh(path, &warnings);
  for (const std::string& w : warnings) std::cerr << "simready: warning: " << w << "\n";
  return mesh;
}

int run_inspect(const std::string& input, bool json) {
  const simready::Mesh mesh = read_input(input);
  const simready::InspectReport report = simready::inspect(mesh, input);
  if (json)
    std::cout << dump_json(simready::to_json(report), 2) << "\n";
  else
    std::cout << simready::format_report(report);
  std::cout.flush();
  if (!std::cout) throw std::runtime_error("cannot write to standard output");
  return kExitOk;
}

/// A one-line progress bar on stderr, drawn only when stderr is a terminal.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  ~ProgressBar() { finish(); }
  void update(const std::string& stage, const std::string& part, double fraction) {
    if (!enabled_) return;
    const int width = 24, filled = static_cast<int>(std::round(std::clamp(fraction, 0.0, 1.0) * width));
    std::string name = part.size() > 24 ? part.substr(0, 21) + "..." : part;
    std::cerr << fmt::format("\r{:<11} {:<24} [{}{}] {:3.0f}%", stage, name, std::string(filled, '#'),
                             std::string(width - filled, ' '), 100.0 * fraction)
              << std::flush;
    drawn_ = true;
  }
  void finish() {
    if (drawn_) std::cerr << "\r" << std::string(70, ' ') << "\r" << std::flush;
    drawn_ = false;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
};

struct ConvertArgs {
  std::string input, output, report;
  std::string merge = "none", priority, project = "source", uv_transfer = "cut";
  std::vector<std::string> csg;
  double max_memory_gib = 0;
  bool no_tetgen = false, quiet = false;
  simready::pipeline::ConvertOptions options;
};

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t comma = s.find(',', start);
    const std::string item = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

int run_convert(ConvertArgs& args) {
  using namespace simready;
  const std::string out_ext = io::lowercase_extension(args.output);
  if (out_ext != "obj" && out_ext != "ply")
    throw InputError(args.output, "output must be an .obj or .ply file");
  pipeline::ConvertOptions& o = args.options;
  o.merge = args.merge == "all" ? pipeline::MergeMode::all : pipeline::MergeMode::none;
  o.priority = split_commas(args.priority);
  for (const std::string& step : args.csg) o.csg.push_back(pipeline::parse_csg_step(step));
  o.project_onto_source = args.project == "source";
  o.run_tetgen = !args.no_tetgen;
  o.uv_transfer = args.uv_transfer;
  if (args.max_memory_gib > 0) o.max_memory_bytes = static_cast<std::size_t>(args.max_memory_gib * double(std::size_t(1) << 30));

  const Mesh source = read_input(args.input);
  ProgressBar bar(!args.quiet && ::isatty(2));
  o.progress = [&](const std::string& stage, const std::string& part, double f) { bar.update(stage, part, f); };
  pipeline::ConvertResult result = pipeline::convert(source, o);
  bar.finish();
  result.report["input"] = args.input;
  result.report["output"] = args.output;
  for (const std::string& w : result.warnings) std::cerr << "simready: warning: " << w << "\n";

  // The report is written even when a part failed: it is the diagnosis.
  if (!args.report.empty())
    io::write_atomically(args.report, [&](std::ostream& out) { out << dump_json(result.report, 2) << "\n"; });
  if (!result.ok()) {
    for (const std::string& f : result.failures) std::cerr << "simready: error: " << f << "\n";
    std::cerr << "simready: error: no output written: the result is not simulation ready\n";
    return kExitInternal;
  }
  // The source's material libraries, referenced from where the output is written, so the
  // original textures apply unchanged.
  for (std::string& lib : result.output.material_libraries) {
    namespace fs = std::filesystem;
    const fs::path from = fs::path(source.source_dir.empty() ? "." : source.source_dir) / lib;
    std::error_code ec;
    const fs::path out_dir = fs::absolute(fs::path(args.output), ec).parent_path();
    const fs::path rel = fs::relative(fs::absolute(from, ec), out_dir, ec);
    if (!ec && !rel.empty()) lib = rel.generic_string();
  }
  if (out_ext == "obj")
    io::write_obj(result.output, args.output);
  else
    io::write_ply(result.output, args.output);

  const nlohmann::json& total = result.report["total"];
  std::cout << fmt::format("simready convert: {} -> {}  ({} parts, {} triangles, {:.2f} s)\n", args.input, args.output,
                           total["parts"].get<std::size_t>(), total["triangles"].get<std::size_t>(),
                           result.report["timings"]["total"].get<double>());
  for (const nlohmann::json& p : result.report["parts"]) {
    const nlohmann::json& v = p["verification"];
    const nlohmann::json& d = p["distance_to_source"]["result_to_source"];
    std::cout << fmt::format("  {:<28} {:>8} triangles  min angle {:5.1f}  max distance {:.3g}% of bbox ({:.1f}% of the "
                             "surface is new)  {}\n",
                             p["name"].get<std::string>(), v["triangles"].get<std::size_t>(),
                             p["quality"]["min_angle_degrees"].get<double>(),
                             100.0 * d["max_fraction_of_bbox_diagonal"].get<double>(),
                             100.0 * d["fraction_beyond_threshold"].get<double>(),
                             v["simulation_ready"].get<bool>() ? "simulation ready" : "NOT READY");
    if (p.contains("uv") && p["uv"].contains("fidelity")) {
      const nlohmann::json& t = p["uv"]["fidelity"]["transferred"];
      std::cout << fmt::format("  {:<28} UVs ({}): p99 {:.2f} texels, max {:.2f}, {:.2f}% broken faces, {:.2f}% with "
                               "density in [0.5, 2], {} flipped\n",
                               "", p["uv"]["mode"].get<std::string>(), t["texels"]["p99"].get<double>(),
                               t["texels"]["max"].get<double>(), t["broken_faces_percent"].get<double>(),
                               t["density_ratio"]["inside_percent"].get<double>(), t["flipped_faces"].get<std::size_t>());
    }
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"simready: turns broken, UV-mapped polygon models into simulation-ready meshes"};
  app.set_version_flag("--version", std::string("simready ") + SIMREADY_VERSION);
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("-j,--jobs", threads, "Worker threads (default: all cores)")->check(CLI::PositiveNumber);

  std::string inspect_input;
  bool inspect_json = false;
  CLI::App* inspect = app.add_subcommand("inspect", "Report the defects of a mesh, per part and in total");
  inspect->add_option("IN", inspect_input, "Input mesh (.obj .gltf .glb .ply .stl .off)")->required();
  inspect->add_flag("--json", inspect_json, "Print one JSON object instead of tables");

  ConvertArgs c;
  auto& o = c.options;
  CLI::App* convert = app.add_subcommand("convert", "Make every part a verified, simulation-ready closed surface");
  convert->add_option("IN", c.input, "Input mesh (.obj .gltf .glb .ply .stl .off)")->required();
  convert->add_option("-o,--output", c.output, "Output mesh (.obj or .ply), one group per part")->required();
  auto* res = convert->add_option("--resolution", o.resolution, "Voxels along the longest side of each part")
                  ->check(CLI::Range(8, 4096));
  convert->add_option("--voxel-size", o.voxel_size, "Voxel size in model units (same for all parts)")
      ->check(CLI::PositiveNumber)
      ->excludes(res);
  convert->add_option("--edge-length", o.edge_length, "Target edge length (default: the source's, within 1 to 8 voxels)")
      ->check(CLI::PositiveNumber);
  convert->add_flag("--adaptive", o.adaptive, "Curvature-driven edge lengths limited by --gradation");
  convert->add_option("--gradation", o.gradation, "Max rate of edge-length change between neighbours (adaptive)")
      ->check(CLI::Range(0.01, 10.0));
  convert->add_option("--min-edge-length", o.min_edge_length, "Adaptive: shortest edge (default: one voxel)")->check(CLI::PositiveNumber);
  convert->add_option("--max-edge-length", o.max_edge_length, "Adaptive: longest edge (default: 4x the uniform length)")->check(CLI::PositiveNumber);
  convert->add_option("--tolerance", o.tolerance, "Adaptive: approximation tolerance (default: 0.1 voxel)")->check(CLI::PositiveNumber);
  convert->add_option("--iterations", o.remesh_iterations, "Remeshing iterations")->check(CLI::Range(0, 100));
  convert->add_option("--project", c.project, "Project the remeshed surface onto the source where it agrees, or onto the isosurface only")
      ->check(CLI::IsMember({"source", "isosurface"}));
  convert->add_option("--merge", c.merge, "none: every part its own closed surface, made disjoint; all: one union")
      ->check(CLI::IsMember({"none", "all"}));
  convert->add_option("--priority", c.priority, "Part order for making parts disjoint (a,b,c; default: file order)");
  convert->add_option("--csg", c.csg, "CSG between parts before anything else: a+b (union), a-b, a*b; repeatable");
  convert->add_option("--clearance", o.clearance, "Gap kept between parts (default: one voxel)")->check(CLI::NonNegativeNumber);
  convert->add_option("--max-memory", c.max_memory_gib, "Memory limit in GiB (default: half the RAM)")->check(CLI::PositiveNumber);
  convert->add_option("--uv-transfer", c.uv_transfer,
                      "UV transfer: cut (along the seams, default), island (island labelling), nearest (proximity "
                      "baseline) or none")
      ->check(CLI::IsMember({"cut", "island", "nearest", "none"}));
  convert->add_option("--texture-size", o.texture_size, "Texels per UV unit for the UV error figures (default: the "
                      "material's texture, else 1024)")->check(CLI::PositiveNumber);
  convert->add_option("--snap-ratio", o.snap_ratio, "Cut: move an edge's end onto a seam instead of splitting closer "
                      "than this fraction of the edge")->check(CLI::Range(0.0, 0.5));
  convert->add_option("--report", c.report, "Write every figure as JSON");
  convert->add_flag("--no-tetgen", c.no_tetgen, "Skip the TetGen check");
  convert->add_flag("-q,--quiet", c.quiet, "No progress bar");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help/version on stdout, errors on stderr
    return code == 0 ? kExitOk : kExitBadInput;
  }

  std::unique_ptr<tbb::global_control> thread_limit;
  if (threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  try {
    if (*inspect) return run_inspect(inspect_input, inspect_json);
    if (*convert) return run_convert(c);
  } catch (const simready::InputError& e) {
    std::cerr << "simready: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "simready: internal error: out of memory\n";
    return kExitInternal;
  } catch (const std::exception& e) {
    std::cerr << "simready: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
  return kExitInternal;
}
