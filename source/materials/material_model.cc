#include <impm/core/exceptions.h>
#include <impm/materials/linear_elastic.h>
#include <impm/materials/material_model.h>
#include <impm/materials/neo_hookean.h>
#include <impm/materials/newtonian_fluid.h>
#include <impm/materials/st_venant_kirchhoff.h>

namespace impm
{
  namespace
  {
    /// Every model, in the order the documentation lists them.
    template <int dim>
    std::vector<std::unique_ptr<MaterialModel<dim>>>
    all_models()
    {
      std::vector<std::unique_ptr<MaterialModel<dim>>> models;
      models.push_back(std::make_unique<LinearElastic<dim>>());
      models.push_back(std::make_unique<NeoHookean<dim>>());
      models.push_back(std::make_unique<StVenantKirchhoff<dim>>());
      models.push_back(std::make_unique<NewtonianFluid<dim>>());
      return models;
    }

    template <int dim>
    std::string
    model_names(const std::string &separator)
    {
      std::string names;
      for (const auto &model : all_models<dim>())
        names += (names.empty() ? "" : separator) + model->name();
      return names;
    }
  } // namespace

  template <int dim>
  void
  declare_material_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    prm.declare_entry(
      "Model",
      "linear elastic",
      Patterns::Selection(model_names<dim>("|")),
      "Constitutive model of the material points: the solids linear elastic "
      "(small strain, seed 2), neo-Hookean and St. Venant-Kirchhoff (finite "
      "strain, doc/solids_and_fsi.md), all with Method = explicit; Newtonian "
      "fluid with Method = iMPM or WCMPM.");
    prm.leave_subsection();
    LinearElastic<dim>::declare_parameters(prm);
    NewtonianFluid<dim>::declare_parameters(prm);
  }

  template <int dim>
  std::unique_ptr<MaterialModel<dim>>
  create_material_model(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    const std::string name = prm.get("Model");
    prm.leave_subsection();
    std::unique_ptr<MaterialModel<dim>> model;
    for (auto &candidate : all_models<dim>())
      if (candidate->name() == name)
        model = std::move(candidate);
    if (model == nullptr)
      throw InputError("Material/Model = " + name + " is not one of " +
                       model_names<dim>(", ") + ".");
    model->parse_parameters(prm);
    return model;
  }

#define IMPM_INSTANTIATE(dim)                                        \
  template void declare_material_parameters<dim>(ParameterHandler &); \
  template std::unique_ptr<MaterialModel<dim>>                         \
  create_material_model<dim>(ParameterHandler &);
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
