#include <impm/core/exceptions.h>
#include <impm/grid/boundary_type.h>

namespace impm
{
  BoundaryType
  parse_boundary_type(const std::string &name)
  {
    if (name == "no slip")
      return BoundaryType::no_slip;
    if (name == "free slip")
      return BoundaryType::free_slip;
    if (name == "fixed")
      return BoundaryType::fixed;
    if (name == "free")
      return BoundaryType::free;
    if (name == "open")
      return BoundaryType::open;
    if (name == "inflow")
      return BoundaryType::inflow;
    throw InputError("unknown boundary type <" + name + ">");
  }

  std::string
  boundary_type_name(const BoundaryType type)
  {
    switch (type)
      {
        case BoundaryType::no_slip:
          return "no slip";
        case BoundaryType::free_slip:
          return "free slip";
        case BoundaryType::fixed:
          return "fixed";
        case BoundaryType::free:
          return "free";
        case BoundaryType::open:
          return "open";
        case BoundaryType::inflow:
          return "inflow";
      }
    return "";
  }

} // namespace impm
