#include <deal.II/base/exceptions.h>

#include <impm/core/parameter_tools.h>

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
