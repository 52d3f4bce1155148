#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/materials/bodies.h>

namespace impm
{
  template <int dim>
  void
  Bodies<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Bodies");
    prm.declare_entry(
      "Number of bodies",
      "0",
      Patterns::Integer(0, max_n_bodies),
      "0: the scene is the one body of subsection Material and subsection "
      "Material points. 1 ... 8: the bodies of subsections Body 0 ... "
      "Body N-1, each with its own Material and Material points (Region, "
      "Initial velocity, Particle file); Material points/Particles per cell "
      "and Interpolation stay common. A point's material id is its body's "
      "number; where regions overlap, the body of the highest number has the "
      "point (a solid placed into body 0's fluid, doc/parameters.md). Method "
      "= WCMPM: body 0 is the fluid, the others solids.");
    for (unsigned int k = 0; k < max_n_bodies; ++k)
      {
        prm.enter_subsection("Body " + std::to_string(k));
        declare_material_parameters<dim>(prm);
        prm.leave_subsection();
      }
    prm.leave_subsection();
  }

  template <int dim>
  unsigned int
  Bodies<dim>::n_bodies_set(ParameterHandler &prm)
  {
    prm.enter_subsection("Bodies");
    const unsigned int n = prm.get_integer("Number of bodies");
    prm.leave_subsection();
    return n;
  }

  template <int dim>
  std::vector<std::string>
  Bodies<dim>::subsection_path(const unsigned int n_set, const unsigned int k)
  {
    if (n_set == 0)
      return {};
    return {"Bodies", "Body " + std::to_string(k)};
  }

  template <int dim>
  std::string
  Bodies<dim>::parameter_prefix(const unsigned int n_set, const unsigned int k)
  {
    std::string prefix;
    for (const std::string &s : subsection_path(n_set, k))
      prefix += s + "/";
    return prefix;
  }

  template <int dim>
  void
  Bodies<dim>::parse_parameters(ParameterHandler &prm)
  {
    const unsigned int n_set = n_bodies_set(prm);
    models.clear();
    for (unsigned int k = 0; k < std::max(n_set, 1u); ++k)
      {
        const SubsectionScope body(prm, subsection_path(n_set, k));
        try
          {
            models.push_back(create_material_model<dim>(prm));
          }
        catch (const InputError &e)
          {
            // The model's message names Material/...; say which body's.
            const std::string what = e.what();
            throw InputError(what.find("Material/") == 0 ?
                               parameter_prefix(n_set, k) + what :
                               what);
          }
      }
  }

  template <int dim>
  bool
  Bodies<dim>::needs_deformation_gradient() const
  {
    for (const auto &model : models)
      if (model->needs_deformation_gradient())
        return true;
    return false;
  }

  template <int dim>
  bool
  Bodies<dim>::all_are(const std::string &name) const
  {
    for (const auto &model : models)
      if (model->name() != name)
        return false;
    return true;
  }

  template class Bodies<1>;
  template class Bodies<2>;
  template class Bodies<3>;
} // namespace impm
