// Orientation repair before the winding number: the generalized winding number counts a face
// with its orientation, so a flipped face dents the solid next to it and an inverted shell
// (normals inwards, common in artists' files) would vanish entirely.
#pragma once

#include "simready/mesh/topology.hpp"

#include <vector>

namespace simready {

struct OrientationRepair {
  std::size_t flipped_in_patches = 0;      ///< triangles flipped to agree with their neighbours
  std::size_t inverted_components = 0;     ///< components turned outwards as a whole
  std::size_t cavities_kept = 0;           ///< inward components inside another shell, left as cavities
};

/// Makes the triangles of every connected patch (connected through two-triangle edges) agree with
/// the larger part of their patch, then turns every component that encloses a negative volume
/// outwards unless it lies inside another (outward) component, where it is a cavity.
OrientationRepair orient_consistently(const std::vector<Vec3>& points, std::vector<Triangle>& triangles);

}  // namespace simready
