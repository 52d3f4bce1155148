#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/point.h>
#include <deal.II/base/tensor.h>
#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>

#include <string>
#include <vector>

namespace impm
{
  /// A comma list of dim doubles (the pattern has checked the length).
  template <int dim>
  inline dealii::Point<dim>
  parse_point(const dealii::ParameterHandler &prm, const std::string &name)
  {
    const std::vector<double> values = dealii::Utilities::string_to_double(
      dealii::Utilities::split_string_list(prm.get(name)));
    if (values.size() != dim)
      throw InputError(name + " = " + prm.get(name) + " has " +
                       std::to_string(values.size()) +
                       " components; Dimension = " + std::to_string(dim) +
                       " needs " + std::to_string(dim) + ".");
    dealii::Point<dim> p;
    for (unsigned int d = 0; d < dim; ++d)
      p[d] = values[d];
    return p;
  }

  inline void
  require_positive(const std::string &name, const double value)
  {
    if (!(value > 0))
      throw InputError(name + " = " + dealii::Utilities::to_string(value) +
                       " is not allowed: it must be > 0.");
  }

  /**
   * A ParameterHandler error (deal.II exception) as a one-paragraph message,
   * without deal.II's source-location boilerplate.
   */
  std::string
  parameter_error_message(const std::exception &exc);

  /**
   * The value of the top-level entry @p name in a parameter file's text, or
   * @p fallback when the file does not set it. Needed for Dimension, which
   * decides how everything else is declared.
   */
  std::string
  find_top_level_entry(const std::string &text,
                       const std::string &name,
                       const std::string &fallback);

  /**
   * Applies a --set override 'Subsection/Subsection/Name=value'.
   * Throws InputError naming the override when the entry does not exist or
   * the value does not match its pattern.
   */
  void
  apply_override(dealii::ParameterHandler &prm, const std::string &assignment);
} // namespace impm
