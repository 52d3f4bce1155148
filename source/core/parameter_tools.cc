#include <deal.II/base/exceptions.h>

#include <deal.II/lac/vector.h>

#include <impm/core/parameter_tools.h>

#include <algorithm>
#include <cctype>
#include <iostream>
#include <sstream>

namespace impm
{
  std::string
  parameter_error_message(const std::exception &exc)
  {
    std::string message;
    if (const auto *deal_exc =
          dynamic_cast<const dealii::ExceptionBase *>(&exc))
      {
        std::ostringstream info;
        deal_exc->print_info(info);
        message = info.str();
      }
    else
      message = exc.what();
    // Collapse deal.II's multi-line layout into readable lines.
    std::string out;
    bool        space = false;
    for (const char c : message)
      {
        if (c == '\n' || c == ' ' || c == '\t')
          space = !out.empty();
        else
          {
            if (space)
              out += ' ';
            space = false;
            out += c;
          }
      }
    return out;
  }

  bool
  entry_was_set(const dealii::ParameterHandler &prm, const std::string &path)
  {
    // ParameterHandler's key: each part mangled (a character other than a
    // letter or digit becomes _ and two hex digits), joined by '.'.
    std::string key;
    for (const char c : path)
      if (c == '/')
        key += '.';
      else if (std::isalnum(static_cast<unsigned char>(c)))
        key += c;
      else
        {
          static const char hex[] = "0123456789abcdef";
          key += '_';
          key += hex[static_cast<unsigned char>(c) / 16];
          key += hex[static_cast<unsigned char>(c) % 16];
        }
    return prm.get_entries_wrongly_not_set().count(key) == 0;
  }

  std::string
  find_top_level_entry(const std::string &text,
                       const std::string &name,
                       const std::string &fallback)
  {
    std::istringstream in(text);
    std::string        line;
    int                depth = 0;
    std::string        value = fallback;
    while (std::getline(in, line))
      {
        line                = line.substr(0, line.find('#'));
        std::string trimmed = dealii::Utilities::trim(line);
        if (trimmed.rfind("subsection", 0) == 0)
          ++depth;
        else if (trimmed == "end")
          --depth;
        else if (depth == 0 && trimmed.rfind("set", 0) == 0)
          {
            const std::string rest = dealii::Utilities::trim(trimmed.substr(3));
            const auto        eq   = rest.find('=');
            if (eq != std::string::npos &&
                dealii::Utilities::trim(rest.substr(0, eq)) == name)
              value = dealii::Utilities::trim(rest.substr(eq + 1));
          }
      }
    return value;
  }

  namespace
  {
    /// The line "Message:  <...>" of deal.II's report of a muParser error.
    std::string
    muparser_message(const std::string &printed)
    {
      const auto start = printed.find("Message:");
      if (start == std::string::npos)
        return {};
      const auto open  = printed.find('<', start);
      const auto close = printed.find('>', open);
      if (open == std::string::npos || close == std::string::npos)
        return {};
      return printed.substr(open + 1, close - open - 1);
    }
  } // namespace

  template <int dim>
  std::string
  parse_function(dealii::Functions::ParsedFunction<dim> &function,
                 dealii::ParameterHandler               &prm,
                 const std::string                      &path)
  {
    const std::string expression = prm.get("Function expression");
    // deal.II reports a muParser error on std::cerr, then throws.
    std::ostringstream printed;
    std::streambuf    *cerr_buffer = std::cerr.rdbuf(printed.rdbuf());
    try
      {
        function.parse_parameters(prm);
        dealii::Vector<double> values(function.n_components);
        function.vector_value(dealii::Point<dim>(), values);
        std::cerr.rdbuf(cerr_buffer);
      }
    catch (const std::exception &exc)
      {
        std::cerr.rdbuf(cerr_buffer);
        std::string reason = muparser_message(printed.str());
        if (reason.empty())
          reason = parameter_error_message(exc);
        throw InputError(path + "/Function expression = " + expression +
                         " (Function constants = " +
                         prm.get("Function constants") +
                         ") is not a valid function of " +
                         (dim == 1 ? "x" : (dim == 2 ? "x, y" : "x, y, z")) +
                         " and t with " +
                         std::to_string(function.n_components) +
                         " component(s), separated by ';': " + reason);
      }
    return expression;
  }

  template <int dim>
  void
  require_finite_value(const std::string        &path,
                       const std::string        &expression,
                       const dealii::Point<dim> &point,
                       const double              value)
  {
    if (std::isfinite(value))
      return;
    std::ostringstream where;
    where << point;
    throw InputError(path + "/Function expression = " + expression +
                     " is " + number_text(value) +
                     " at the point (" + where.str() +
                     "); it must be finite wherever it is used.");
  }

  template std::string
  parse_function(dealii::Functions::ParsedFunction<1> &,
                 dealii::ParameterHandler &,
                 const std::string &);
  template std::string
  parse_function(dealii::Functions::ParsedFunction<2> &,
                 dealii::ParameterHandler &,
                 const std::string &);
  template std::string
  parse_function(dealii::Functions::ParsedFunction<3> &,
                 dealii::ParameterHandler &,
                 const std::string &);
  template void
  require_finite_value(const std::string &,
                       const std::string &,
                       const dealii::Point<1> &,
                       double);
  template void
  require_finite_value(const std::string &,
                       const std::string &,
                       const dealii::Point<2> &,
                       double);
  template void
  require_finite_value(const std::string &,
                       const std::string &,
                       const dealii::Point<3> &,
                       double);

  void
  apply_override(dealii::ParameterHandler &prm, const std::string &assignment)
  {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos)
      throw InputError("--set '" + assignment +
                       "' is not of the form 'Subsection/Name=value'.");
    const std::vector<std::string> path =
      dealii::Utilities::split_string_list(assignment.substr(0, eq), '/');
    const std::string value =
      dealii::Utilities::trim(assignment.substr(eq + 1));
    // split_string_list drops empty pieces only at the end: "=1", " =1" and
    // "A//B=1" give an empty list or an empty name.
    if (path.empty() ||
        std::find(path.begin(), path.end(), std::string()) != path.end())
      throw InputError("--set '" + assignment +
                       "': the parameter name before '=' is empty or has "
                       "an empty subsection; it must be of the form "
                       "'Subsection/Name=value'.");
    unsigned int entered = 0;
    try
      {
        for (; entered + 1 < path.size(); ++entered)
          prm.enter_subsection(path[entered]);
        prm.set(path.back(), value);
      }
    catch (const dealii::ParameterHandler::ExcEntryUndeclared &)
      {
        for (; entered > 0; --entered)
          prm.leave_subsection();
        throw InputError(
          "--set '" + assignment + "': no parameter '" +
          assignment.substr(0, eq) +
          "' is declared (impm --print-parameters lists them all).");
      }
    catch (const std::exception &exc)
      {
        for (; entered > 0; --entered)
          prm.leave_subsection();
        throw InputError("--set '" + assignment +
                         "': " + parameter_error_message(exc));
      }
    for (; entered > 0; --entered)
      prm.leave_subsection();
  }
} // namespace impm
