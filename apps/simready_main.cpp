// The simready command-line tool: a thin front end over the library.
// Exit codes: 0 done, 2 bad input or usage (message names the file and the problem), 1 internal failure.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/inspect.hpp"

#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <new>

namespace {

constexpr int kExitOk = 0;
constexpr int kExitInternal = 1;
constexpr int kExitBadInput = 2;

int run_inspect(const std::string& input, bool json) {
  simready::io::Warnings warnings;
  const simready::Mesh mesh = simready::io::read_mesh(input, &warnings);
  for (const std::string& w : warnings) std::cerr << "simready: warning: " << w << "\n";
  const simready::InspectReport report = simready::inspect(mesh, input);
  if (json)
    // Names come from the file and need not be valid UTF-8: replace bad bytes rather than fail.
    std::cout << simready::to_json(report).dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  else
    std::cout << simready::format_report(report);
  std::cout.flush();
  if (!std::cout) throw std::runtime_error("cannot write to standard output");
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"simready: turns broken, UV-mapped polygon models into simulation-ready meshes"};
  app.set_version_flag("--version", std::string("simready ") + SIMREADY_VERSION);
  app.require_subcommand(1);

  std::string inspect_input;
  bool inspect_json = false;
  CLI::App* inspect = app.add_subcommand("inspect", "Report the defects of a mesh, per part and in total");
  inspect->add_option("IN", inspect_input, "Input mesh (.obj .gltf .glb .ply .stl .off)")->required();
  inspect->add_flag("--json", inspect_json, "Print one JSON object instead of tables");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help/version on stdout, errors on stderr
    return code == 0 ? kExitOk : kExitBadInput;
  }

  try {
    if (*inspect) return run_inspect(inspect_input, inspect_json);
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
