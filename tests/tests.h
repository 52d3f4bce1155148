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
