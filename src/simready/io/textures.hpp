// The textures a model's materials use, and their sizes: UV errors are measured in texels.
#pragma once

#include "simready/mesh/mesh.hpp"

#include <array>
#include <map>
#include <optional>
#include <string>

namespace simready {

/// Diffuse texture (`map_Kd`, options skipped) of every material named in the OBJ material
/// libraries of \p mesh, as paths joined to the mesh's source_dir. Unreadable libraries are
/// skipped (a missing .mtl does not stop a conversion).
std::map<std::string, std::string> diffuse_textures(const Mesh& mesh);

/// Width and height of a PNG or JPEG image from its header; nullopt when the file cannot be read
/// or is neither.
std::optional<std::array<int, 2>> image_size(const std::string& path);

}  // namespace simready
