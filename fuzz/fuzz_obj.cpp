// libFuzzer target for the OBJ reader, and inspect() on whatever it accepts.
// Any exception other than InputError, any sanitizer report, hang or crash is a finding.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/inspect.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  simready::Mesh mesh;
  try {
    mesh = simready::io::read_obj_text(text, "fuzz.obj");
  } catch (const simready::InputError&) {
    return 0;  // rejected cleanly: the expected outcome for malformed input
  }
  simready::validate_structure(mesh);  // throws (a finding) if the reader built an inconsistent mesh
  const simready::InspectReport report = simready::inspect(mesh, "fuzz.obj");
  (void)simready::to_json(report).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return 0;
}
