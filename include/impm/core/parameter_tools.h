#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/parsed_function.h>
#include <deal.II/base/point.h>
#include <deal.II/base/tensor.h>
#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>

#include <cmath>
#include <iomanip>
#include <sstream>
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
      {
        if (!std::isfinite(values[d]))
          throw InputError(name + " = " + prm.get(name) +
                           " is not allowed: its components must be finite.");
        p[d] = values[d];
      }
    return p;
  }

  /// A number for a message: six significant digits, nan or inf by name.
  inline std::string
  number_text(const double value)
  {
    if (std::isnan(value))
      return "nan";
    std::ostringstream out;
    out << std::setprecision(6) << value;
    return out.str();
  }

  inline void
  require_positive(const std::string &name, const double value)
  {
    if (!(value > 0))
      throw InputError(name + " = " + dealii::Utilities::to_string(value) +
                       " is not allowed: it must be > 0.");
  }

  /**
   * Parses @p function from the subsection of @p prm entered now
   * (ParsedFunction::parse_parameters) and evaluates it once at the origin,
   * where muParser compiles the expression. A bad expression, a wrong
   * number of components or a malformed constant is then an InputError
   * that names @p path (the function's subsection, "Material points/Region")
   * and muParser's reason, at set-up rather than in the first step; the
   * lines deal.II writes to std::cerr about it are caught here. Returns the
   * expression, for the messages of require_finite_value().
   */
  template <int dim>
  std::string
  parse_function(dealii::Functions::ParsedFunction<dim> &function,
                 dealii::ParameterHandler               &prm,
                 const std::string                      &path);

  /**
   * Throws InputError when @p value, the function of @p path (with
   * @p expression) at @p point, is not finite: a function of the input
   * that is NaN or infinite where it is used would otherwise be read as a
   * number (a comparison with NaN is false).
   */
  template <int dim>
  void
  require_finite_value(const std::string        &path,
                       const std::string        &expression,
                       const dealii::Point<dim> &point,
                       const double              value);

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
   * True when the input (the file or a --set) gave the entry @p path
   * ("Time stepping/Scheme"), declared with has_to_be_set = true:
   * ParameterHandler records which of those entries were set. For a
   * default that depends on another parameter (doc/parameters.md).
   */
  bool
  entry_was_set(const dealii::ParameterHandler &prm, const std::string &path);

  /**
   * Enters the subsections of @p path (outermost first) and leaves them
   * again when it goes out of scope, also when an exception unwinds: for
   * reading a body's subsections with the functions that read the one-body
   * scene's (Bodies).
   */
  class SubsectionScope
  {
  public:
    SubsectionScope(dealii::ParameterHandler       &prm,
                    const std::vector<std::string> &path)
        : prm(prm)
    {
      for (const std::string &name : path)
        {
          prm.enter_subsection(name);
          ++depth;
        }
    }
    ~SubsectionScope()
    {
      for (; depth > 0; --depth)
        prm.leave_subsection();
    }
    SubsectionScope(const SubsectionScope &) = delete;
    SubsectionScope &
    operator=(const SubsectionScope &) = delete;

  private:
    dealii::ParameterHandler &prm;
    unsigned int              depth = 0;
  };

  /**
   * Applies a --set override 'Subsection/Subsection/Name=value'.
   * Throws InputError naming the override when the entry does not exist or
   * the value does not match its pattern.
   */
  void
  apply_override(dealii::ParameterHandler &prm, const std::string &assignment);
} // namespace impm
