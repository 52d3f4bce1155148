// Shared set-up of the .cc tests: deallog to the file `output` that numdiff
// compares with NAME.output, and a helper to build a Simulator from a
// parameter string.
#pragma once

#include <deal.II/base/logstream.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/parameter_handler.h>

#include <impm/core/simulator.h>

#include <fstream>
#include <memory>
#include <sstream>
#include <string>

using namespace dealii;

/// Opens `output` on rank 0 and attaches deallog to it.
inline std::ofstream &
initlog()
{
  static std::ofstream logfile;
  if (Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    {
      logfile.open("output");
      deallog.attach(logfile, /*print_job_id=*/false);
    }
  deallog.depth_console(0);
  deallog << std::setprecision(8);
  return logfile;
}

/// A Simulator for the parameter text @p prm_text (output in @p folder).
/// The small iMPM dam break of the checkpoint tests (a 1.6 x 0.8 m box of
/// 0.02 m cells, 0.6 x 0.4 m of water) up to its Postprocess subsection,
/// which each test adds.
inline const std::string small_dam_break = R"(
set Dimension = 2
set Method    = iMPM
subsection Grid
  set Lower corner = 0, 0
  set Upper corner = 1.6, 0.8
  set Cell size    = 0.02
end
subsection Material
  set Model     = Newtonian fluid
  set Density   = 1000
  set Viscosity = 1.01e-3
end
subsection Material points
  set Particles per cell = 2
  subsection Region
    set Function expression = (x < 0.6 && y < 0.4) ? 1 : 0
  end
end
subsection Gravity
  set Vector = 0, -9.8
end
subsection Time stepping
  set CFL number = 0.5
end
)";

/// @p prm with its first occurrence of @p old_text replaced by @p text
/// (a variant of a test's scene); the text must be there.
inline std::string
with(std::string prm, const std::string &old_text, const std::string &text)
{
  const auto at = prm.find(old_text);
  AssertThrow(at != std::string::npos,
              ExcMessage("the scene has no <" + old_text + ">"));
  return prm.replace(at, old_text.size(), text);
}

template <int dim>
std::unique_ptr<impm::Simulator<dim>>
make_simulator(const std::string &prm_text, const std::string &folder, std::ostream &progress)
{
  ParameterHandler prm;
  impm::Simulator<dim>::declare_parameters(prm);
  prm.parse_input_from_string(prm_text);
  prm.set("Output directory", folder);
  return std::make_unique<impm::Simulator<dim>>(prm, ".", MPI_COMM_WORLD, progress);
}

/// "true"/"false" for checks that deallog records.
inline const char *
yes_no(const bool b)
{
  return b ? "true" : "false";
}
