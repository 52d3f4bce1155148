// Shared set-up of the .cc tests: deallog to the file `output` that numdiff
// compares with NAME.output, and a helper to build a Simulator from a
// parameter string.
#pragma once

#include <deal.II/base/logstream.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/parameter_handler.h>

#include <impm/core/simulator.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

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

/// The explicit block of the checkpoint tests (a linear elastic 2D block
/// thrown with a shear velocity, USL, 0.05 m cells, 2 x 2 points per cell)
/// up to its Postprocess subsection, which each test adds.
inline const std::string small_block = R"(
set Dimension = 2
subsection Grid
  set Lower corner = 0, 0
  set Upper corner = 1, 1
  set Cell size    = 0.05
end
subsection Material
  set Density         = 1000
  set Young's modulus = 1e5
  set Poisson's ratio = 0.3
end
subsection Material points
  set Particles per cell = 2
  subsection Region
    set Function expression = (x > 0.3 && x < 0.6 && y > 0.5 && y < 0.8) ? 1 : 0
  end
  subsection Initial velocity
    set Function expression = 0.5 + 2*(y - 0.65); 0.2*(x - 0.45)
  end
end
subsection Time stepping
  set CFL number = 0.1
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

/// @p prm ending at @p end_time with a checkpoint every @p interval steps,
/// resumed from the folder's newest checkpoint if @p resume.
inline std::string
with_checkpoint(const std::string &prm,
                const double       end_time,
                const unsigned int interval,
                const bool         resume)
{
  return prm + "set End time = " + Utilities::to_string(end_time, 17) +
         "\nsubsection Checkpoint\n  set Interval = " +
         std::to_string(interval) +
         "\n  set Resume = " + (resume ? "true" : "false") + "\nend\n";
}

/// The statistics rows of a run of @p prm on @p comm (output in @p folder;
/// nothing on the ranks outside @p comm, MPI_COMM_NULL). @p columns gets
/// the statistics' column names, @p progress (if given) what the run printed.
template <int dim = 2>
std::vector<std::vector<double>>
run_on(const std::string        &prm,
       const std::string        &folder,
       MPI_Comm                  comm,
       std::vector<std::string> &columns,
       std::string              *progress = nullptr)
{
  if (comm == MPI_COMM_NULL)
    return {};
  ParameterHandler parameters;
  impm::Simulator<dim>::declare_parameters(parameters);
  parameters.parse_input_from_string(prm);
  parameters.set("Output directory", folder);
  std::ostringstream printed;
  impm::Simulator<dim> sim(parameters, ".", comm, printed);
  sim.run();
  if (progress != nullptr)
    *progress = printed.str();
  columns = sim.get_statistics().columns();
  return sim.get_statistics().rows();
}

/// The largest difference between two runs' statistics over every column but
/// wall_time, relative to the column's largest magnitude in @p a (absolute
/// where that is 0); infinite if the runs have different numbers of rows.
inline double
largest_relative_difference(const std::vector<std::vector<double>> &a,
                            const std::vector<std::vector<double>> &b,
                            const std::vector<std::string>         &columns)
{
  if (a.size() != b.size())
    return std::numeric_limits<double>::infinity();
  double worst = 0;
  for (unsigned int c = 0; c < columns.size(); ++c)
    {
      if (columns[c] == "wall_time")
        continue;
      double scale = 0, diff = 0;
      for (unsigned int r = 0; r < a.size(); ++r)
        {
          scale = std::max(scale, std::abs(a[r][c]));
          diff  = std::max(diff, std::abs(a[r][c] - b[r][c]));
        }
      worst = std::max(worst, scale > 0 ? diff / scale : diff);
    }
  return worst;
}
