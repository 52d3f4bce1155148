#include <impm/methods/explicit/explicit_method.h>
#include <impm/methods/explicit/multi_velocity_contact.h>
#include <impm/methods/impm/incompressible.h>
#include <impm/methods/interface.h>
#include <impm/methods/wcmpm/weakly_compressible.h>

namespace impm
{
  namespace Methods
  {
    template <int dim>
    void
    declare_parameters(ParameterHandler &prm)
    {
      IncompressibleMPM<dim>::declare_parameters(prm);
      MultiVelocityContact<dim>::declare_parameters(prm);
    }

    template <int dim>
    std::unique_ptr<Interface<dim>>
    create(const Method method, ParameterHandler &prm, const Scene<dim> &scene)
    {
      switch (method)
        {
          case Method::explicit_mpm:
            return std::make_unique<Explicit<dim>>(scene, prm);
          case Method::WCMPM:
            return std::make_unique<WeaklyCompressible<dim>>(scene, prm);
          case Method::iMPM:
            return std::make_unique<Incompressible<dim>>(scene, prm);
        }
      Assert(false, ExcInternalError());
      return nullptr;
    }

#define IMPM_INSTANTIATE(dim)                                      \
  template void declare_parameters<dim>(ParameterHandler &);       \
  template std::unique_ptr<Interface<dim>> create<dim>(const Method, \
                                                       ParameterHandler &, \
                                                       const Scene<dim> &);
    IMPM_INSTANTIATE(1)
    IMPM_INSTANTIATE(2)
    IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
  } // namespace Methods
} // namespace impm
