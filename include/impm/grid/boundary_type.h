#pragma once

#include <string>

namespace impm
{
  /// The boundary types of doc/grid.md, one per face of the box
  /// and one for the obstacle's faces (doc/geometry.md).
  enum class BoundaryType
  {
    no_slip,
    free_slip,
    fixed,
    free,
    open,
    inflow
  };

  BoundaryType
  parse_boundary_type(const std::string &name);

  std::string
  boundary_type_name(BoundaryType type);
} // namespace impm
