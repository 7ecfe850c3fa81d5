// TetGen (libtet1.5, library API) as the final judge of a closed surface: if TetGen can build a
// constrained Delaunay tetrahedralization that preserves the surface (-pY), a finite-element
// solver can run on it.
#pragma once

#include "simready/mesh/topology.hpp"

#include <string>
#include <vector>

namespace simready::tet {

struct TetgenCheck {
  bool accepted = false;
  int error_code = 0;           ///< TetGen's code when it refused (3: self-intersection, ...)
  std::string message;          ///< why it refused, in words
  std::size_t tetrahedra = 0;
  std::size_t points = 0;       ///< output points (Steiner points included)
  double seconds = 0;
};

/// Tetrahedralizes the closed surface with `-pY` (plus \p extra_switches), in a child process, and reports whether
/// TetGen accepted it. Never throws for a refused surface; the result says why.
TetgenCheck tetgen_accepts(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                           const std::string& extra_switches = "");

}  // namespace simready::tet
