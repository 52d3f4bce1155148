#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/core/parameters.h>

namespace impm
{
  namespace
  {
    constexpr Method all_methods[] = {Method::explicit_mpm,
                                      Method::iMPM,
                                      Method::WCMPM};
  }

  std::string
  method_name(const Method method)
  {
    switch (method)
      {
        case Method::explicit_mpm:
          return "explicit";
        case Method::iMPM:
          return "iMPM";
        case Method::WCMPM:
          return "WCMPM";
      }
    return "?";
  }

  template <int dim>
  void
  RunParameters<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.declare_entry("Dimension",
                      "2",
                      Patterns::Integer(1, 3),
                      "Space dimension of the run: 1, 2 or 3.");
    std::string methods;
    for (const Method m : all_methods)
      methods += (methods.empty() ? "" : "|") + method_name(m);
    prm.declare_entry(
      "Method",
      method_name(Method::explicit_mpm),
      Patterns::Selection(methods),
      "explicit: the explicit MPM for solids (seed 2 section 2), Material/"
      "Model = linear elastic. iMPM: the incompressible MPM for free-surface "
      "flow (seed 1 sections 3-6). WCMPM: the weakly compressible MPM (seed 1 "
      "section 2) with the Equation of state. iMPM and WCMPM need Material/"
      "Model = Newtonian fluid and Dimension 2 or 3.");
    prm.declare_entry(
      "Mode",
      "simulate",
      Patterns::Selection("simulate|stability analysis"),
      "simulate: run the time loop to End time. stability analysis: no "
      "simulation; the exact critical time step of a one-point-per-cell "
      "layout against the formulas, written to stability.csv (Dimension 1 "
      "and 2, subsection Stability analysis).");
    prm.declare_entry("End time",
                      "1",
                      Patterns::Double(0),
                      "Simulated end time (s), > 0.");
    prm.declare_entry(
      "Output directory",
      "output",
      Patterns::DirectoryName(),
      "Folder for statistics.csv and the VTU files, relative to the "
      "working directory; created when missing. --output-directory "
      "overrides it.");
  }

  template <int dim>
  void
  RunParameters<dim>::parse_parameters(ParameterHandler &prm)
  {
    mode     = prm.get("Mode") == "stability analysis" ? Mode::stability_analysis
                                                       : Mode::simulate;
    end_time = prm.get_double("End time");
    require_positive("End time", end_time);
    output_directory = Utilities::trim(prm.get("Output directory"));
    if (output_directory.empty())
      throw InputError("Output directory is empty: it must name the "
                       "directory for the run's files (e.g. output/run).");
    for (const Method m : all_methods)
      if (method_name(m) == prm.get("Method"))
        method = m;
  }

  template struct RunParameters<1>;
  template struct RunParameters<2>;
  template struct RunParameters<3>;
} // namespace impm
