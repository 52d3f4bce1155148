#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/grid/inflow.h>

#include <cmath>

namespace impm
{
  template <int dim>
  Inflow<dim>::Inflow()
      : function(dim)
  {}

  template <int dim>
  void
  Inflow<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Inflow velocity");
    Functions::ParsedFunction<dim>::declare_parameters(prm, dim);
    prm.leave_subsection();
  }

  template <int dim>
  void
  Inflow<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Inflow velocity");
    expression =
      parse_function(function, prm, "Grid/Boundary/Inflow velocity");
    prm.leave_subsection();
  }

  template <int dim>
  void
  Inflow<dim>::build_sites(
    const std::array<BoundaryType, 2 * dim + 1> &boundary_types,
    const Point<dim>                            &lower_corner,
    const Point<dim>                            &upper_corner,
    const double                                 site_spacing)
  {
    lower   = lower_corner;
    upper   = upper_corner;
    spacing = site_spacing;
    faces.clear();
    for (unsigned int f = 0; f < 2 * dim; ++f)
      if (boundary_types[f] == BoundaryType::inflow)
        {
          Face        face{f, {}, {}};
          std::size_t n = 1;
          for (unsigned int d = 0; d < dim; ++d)
            {
              face.n_sites[d] =
                d == f / 2 ? 1 :
                             static_cast<unsigned int>(std::round(
                               (upper[d] - lower[d]) / spacing));
              n *= face.n_sites[d];
            }
          face.depth.assign(n, 0.);
          faces.push_back(face);
        }
  }

  template <int dim>
  Tensor<1, dim>
  Inflow<dim>::velocity(const Point<dim> &x, const double t) const
  {
    function.set_time(t);
    Tensor<1, dim> u;
    for (unsigned int d = 0; d < dim; ++d)
      {
        u[d] = function.value(x, d);
        require_finite_value("Grid/Boundary/Inflow velocity",
                             expression + " at t = " + number_text(t),
                             x,
                             u[d]);
      }
    return u;
  }

  template <int dim>
  void
  Inflow<dim>::save(SavedState &state) const
  {
    for (const Face &face : faces)
      state.set("inflow/depth_" + std::to_string(face.face), face.depth);
  }

  template <int dim>
  void
  Inflow<dim>::load(const SavedState &state)
  {
    for (Face &face : faces)
      {
        const std::string name = "inflow/depth_" + std::to_string(face.face);
        if (!state.has(name) ||
            state.get_vector(name).size() != face.depth.size())
          throw InputError(
            "the checkpoint " + state.source() +
            " was written without the inflow face " + std::to_string(face.face) +
            " of this run or with another Cell size or Particles per cell: "
            "resume with the checkpoint's Grid/Boundary and Material points.");
        face.depth = state.get_vector(name);
        for (const double d : face.depth)
          if (!(d >= 0 && d < spacing))
            throw InputError("the checkpoint " + state.source() + " holds " +
                             name + " = " + number_text(d) +
                             ": a depth in [0, " + number_text(spacing) +
                             ") was expected.");
      }
  }

  template class Inflow<1>;
  template class Inflow<2>;
  template class Inflow<3>;
} // namespace impm
