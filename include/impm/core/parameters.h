#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/tensor.h>

#include <string>

namespace impm
{
  using namespace dealii;

  /// The solution method (`Method`).
  enum class Method
  {
    explicit_mpm, ///< explicit MPM for solids (seed 2 section 2)
    iMPM,         ///< incompressible MPM (seed 1 sections 3-6)
    WCMPM         ///< weakly compressible MPM (seed 1 section 2)
  };

  /// The parameter value of @p method: explicit, iMPM, WCMPM.
  std::string
  method_name(const Method method);

  /// What a run does (`Mode`).
  enum class Mode
  {
    simulate,          ///< the time loop to End time
    stability_analysis ///< the exact critical step against the formulas
  };

  /**
   * The top-level parameters of a run (Dimension, Method, Mode, End time,
   * Output directory), parsed once into typed fields.
   */
  template <int dim>
  struct RunParameters
  {
    static void
    declare_parameters(ParameterHandler &prm);
    /// InputError for values out of range.
    void
    parse_parameters(ParameterHandler &prm);

    Method         method = Method::explicit_mpm;
    Mode           mode   = Mode::simulate;
    double         end_time = 1;
    std::string    output_directory;

    bool
    fluid() const
    {
      return method != Method::explicit_mpm;
    }
  };
} // namespace impm
