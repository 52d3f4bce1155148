#include <impm/core/exceptions.h>
#include <impm/materials/linear_elastic.h>
#include <impm/materials/material_model.h>
#include <impm/materials/newtonian_fluid.h>

namespace impm
{
  template <int dim>
  void
  declare_material_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Material");
    prm.declare_entry(
      "Model",
      "linear elastic",
      Patterns::Selection(LinearElastic<dim>().name() + "|" +
                          NewtonianFluid<dim>().name()),
      "Constitutive model of the material points: linear elastic (Method = "
      "explicit) or Newtonian fluid (Method = iMPM or WCMPM).");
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
    if (name == LinearElastic<dim>().name())
      model = std::make_unique<LinearElastic<dim>>();
    else if (name == NewtonianFluid<dim>().name())
      model = std::make_unique<NewtonianFluid<dim>>();
    else
      throw InputError("Material/Model = " + name +
                       " is not one of linear elastic, Newtonian fluid.");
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
