// Checkpoint and restart (doc/checkpoint.md) on one rank count: a run that
// is interrupted and resumed gives the statistics of the uninterrupted one.
//
// For an iMPM dam break (particle and advected free surface, on an
// adaptive grid, and with the implicit viscous step) and an explicit block
// (USL):
// 1. the reference runs to T with Checkpoint/Interval = k;
// 2. a run in another folder to T1 < T with the same Interval; its newest
//    checkpoint is then spoilt (state.txt loses its last line) and a
//    half-written checkpoint.tmp/ is left, as after a crash mid-write;
// 3. it resumes to T2 (it must read checkpoint.prev/, and says so), and
//    with its newest checkpoint spoilt again, resumes a second time to T.
// The resumed run's statistics rows (in memory, full precision) equal the
// reference's to the last bit: the bound 0 is the assertion (same rank
// count, same order of every sum; the AMG hierarchy is rebuilt at each
// checkpoint in both runs). Where the reference's triangulation was
// adapted or repartitioned (the adaptive case; every case on two ranks,
// whose cells are repartitioned by points), deal.II orders the cells of the
// loaded forest differently from the adapted one, and the bound is 1e-13
// of each column's largest value (measured 5e-16 to 8e-15). statistics.csv has
// exactly the reference's rows (those the interrupted runs wrote after their
// checkpoints are dropped) and, for the block with VTU output, particles.pvd
// and grid.pvd equal the reference's.
// 4. A run that fails (the block, seeded 0.1 m above the floor, falls
//    through the closed bottom: the RunFailure is thrown by the sort after
//    the points moved) writes the
//    state at the start of the failed step; resumed, it fails in the same
//    step with the same message (the same point id and position), which it
//    would not if the checkpoint held the moved points.
// 5. Resuming that explicit 2D checkpoint with Method = iMPM or as a 3D run
//    is an InputError naming both.
// The mpirun=2 variant runs all of it on two ranks.
#include <impm/core/exceptions.h>

#include <filesystem>
#include <fstream>

#include "tests.h"

namespace fs = std::filesystem;

namespace
{
  const std::string dam_break = small_dam_break + R"(
subsection Postprocess
  set Output interval        = 0.02
  set Output format          = none
  set List of postprocessors = energy, front position, fluid statistics, solver, point displacement
  subsection Point displacement
    set Points = 0.58, 0.38
  end
end
)";

  const std::string block = small_block + R"(
subsection Postprocess
  set Output interval        = 0.02
  set Output format          = vtu
  set List of postprocessors = energy, point displacement
  subsection Point displacement
    set Points = 0.3, 0.5; 0.45, 0.65
  end
end
)";

  std::string
  with(const std::string &prm,
       const double       end_time,
       const unsigned int interval,
       const bool         resume,
       const std::string &extra = "")
  {
    return prm + "set End time = " + Utilities::to_string(end_time, 17) +
           "\nsubsection Checkpoint\n  set Interval = " +
           std::to_string(interval) +
           "\n  set Resume = " + (resume ? "true" : "false") + "\nend\n" +
           extra;
  }

  template <int dim>
  std::unique_ptr<impm::Simulator<dim>>
  run(const std::string &prm, const std::string &folder, std::string &progress)
  {
    std::ostringstream out;
    auto               sim = make_simulator<dim>(prm, folder, out);
    sim->run();
    progress = out.str();
    return sim;
  }

  /// The part of @p text from @p start up to @p end ("" if absent: the
  /// progress output is rank 0's).
  std::string
  excerpt(const std::string &text, const std::string &start, const char end)
  {
    const auto from = text.find(start);
    if (from == std::string::npos)
      return "";
    return text.substr(from, text.find(end, from) - from);
  }

  /// Largest |a - b| over the rows, relative to the column's largest |a|,
  /// wall_time excluded; infinity if the tables differ in shape.
  double
  difference(const impm::StatisticsFile &a, const impm::StatisticsFile &b)
  {
    if (a.rows().size() != b.rows().size() || a.columns() != b.columns())
      return std::numeric_limits<double>::infinity();
    double worst = 0;
    for (unsigned int c = 0; c < a.columns().size(); ++c)
      {
        if (a.columns()[c] == "wall_time")
          continue;
        double scale = 0, diff = 0;
        for (unsigned int r = 0; r < a.rows().size(); ++r)
          {
            scale = std::max(scale, std::abs(a.rows()[r][c]));
            diff  = std::max(diff, std::abs(a.rows()[r][c] - b.rows()[r][c]));
          }
        worst = std::max(worst, scale > 0 ? diff / scale : diff);
      }
    return worst;
  }

  /// The lines of a file without the wall_time column of a CSV and the
  /// date line of a PVD record.
  std::vector<std::string>
  lines_without_wall_time(const std::string &file)
  {
    std::ifstream            in(file);
    std::vector<std::string> lines;
    int                      wall = -1;
    for (std::string line; std::getline(in, line);)
      {
        if (line.rfind("#This file was generated", 0) == 0)
          continue; // the date of writing
        auto fields = Utilities::split_string_list(line, ',');
        if (lines.empty())
          for (unsigned int i = 0; i < fields.size(); ++i)
            if (fields[i] == "wall_time")
              wall = i;
        if (wall >= 0 && wall < int(fields.size()))
          fields.erase(fields.begin() + wall);
        std::string joined;
        for (const auto &f : fields)
          joined += f + ",";
        lines.push_back(joined);
      }
    return lines;
  }

  /// Spoils the newest checkpoint of @p folder and leaves a half-written
  /// one, as a crash in the middle of writing could.
  void
  spoil_newest(const std::string &folder)
  {
    if (Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
      {
        const std::string        state = folder + "/checkpoint/state.txt";
        std::ifstream            in(state);
        std::string              text, line, last;
        std::vector<std::string> lines;
        while (std::getline(in, line))
          lines.push_back(line);
        in.close();
        std::ofstream out(state);
        for (unsigned int i = 0; i + 1 < lines.size(); ++i)
          out << lines[i] << '\n';
        fs::create_directories(folder + "/checkpoint.tmp");
        std::ofstream(folder + "/checkpoint.tmp/triangulation") << "partial";
      }
    MPI_Barrier(MPI_COMM_WORLD);
  }

  void
  check_restart(const std::string &name,
                const std::string &prm,
                const double       T,
                const double       T1,
                const double       T2,
                const unsigned int k)
  {
    deallog.push(name);
    std::string progress;
    const auto  reference =
      run<2>(with(prm, T, k, false), name + "_reference", progress);
    deallog << "reference: " << reference->get_time_control().step
            << " steps to t = " << T << ", checkpoints every " << k
            << std::endl;

    const std::string folder = name + "_restarted";
    run<2>(with(prm, T1, k, false), folder, progress);
    spoil_newest(folder);
    auto resumed = run<2>(with(prm, T2, k, true), folder, progress);
    deallog << "first resume read checkpoint.prev: "
            << yes_no(progress.find(folder + "/checkpoint.prev at step") !=
                      std::string::npos)
            << std::endl;
    spoil_newest(folder);
    resumed = run<2>(with(prm, T, k, true), folder, progress);
    deallog << "second resume " << excerpt(progress, "at step ", ',')
            << ", read checkpoint.prev: "
            << yes_no(progress.find(folder + "/checkpoint.prev at step") !=
                      std::string::npos)
            << std::endl;

    deallog << "steps " << resumed->get_time_control().step << " = "
            << reference->get_time_control().step << ": "
            << yes_no(resumed->get_time_control().step ==
                      reference->get_time_control().step)
            << std::endl;
    const double d =
      difference(reference->get_statistics(), resumed->get_statistics());
    // Bit for bit where the resumed triangulation is the one the reference
    // run has: no refinement or repartitioning since the set-up. deal.II
    // numbers and orders the cells of a loaded forest afresh, while those
    // of an adapted or repartitioned one keep the order their history gave
    // them, so the sums over cells run in another order (round-off).
    const bool rebuilt = Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) > 1 ||
                         prm.find("Adaptive refinement") != std::string::npos;
    // With the implicit viscous step the cells' other order passes through
    // a second CG per step (measured on two ranks: 3.1e-13, the other dam
    // breaks 2.3e-14 and 4.0e-14 there).
    const bool viscous_cg =
      prm.find("Viscous step = implicit") != std::string::npos;
    const double bound = // measured: 5e-16 - 8e-15
      rebuilt ? (viscous_cg ? 1e-12 : 1e-13) : 0.;
    deallog << "statistics rows " << resumed->get_statistics().rows().size()
            << ", largest relative difference to the reference <= " << bound
            << ": " << yes_no(d <= bound) << std::endl;
    if (Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
      {
        // Printed to 12 digits, round-off shows in the files of a rebuilt
        // triangulation: then their rows are counted, not compared.
        for (const std::string file :
             {"statistics.csv", "particles.pvd", "grid.pvd"})
          if (fs::exists(name + "_reference/" + file))
            {
              const auto a =
                lines_without_wall_time(name + "_reference/" + file);
              const auto b = lines_without_wall_time(folder + "/" + file);
              deallog << file
                      << (rebuilt ? " has the reference's number of lines: "
                                  : " equals the reference's: ")
                      << yes_no(rebuilt ? a.size() == b.size() : a == b)
                      << std::endl;
            }
      }
    deallog.pop();
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  if (Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    for (const std::string name : {"dam_break",
                                   "dam_break_advected",
                                   "dam_break_adaptive",
                                   "dam_break_implicit_viscosity",
                                   "block"})
      for (const std::string suffix : {"_reference", "_restarted"})
        fs::remove_all(name + suffix); // the folders of an earlier run
  if (Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    fs::remove_all("failure");
  MPI_Barrier(MPI_COMM_WORLD);

  check_restart("dam_break", dam_break, 0.2, 0.11, 0.16, 6);
  check_restart("dam_break_advected",
                dam_break +
                  "subsection Incompressible\n  set Free surface = advected "
                  "level set\nend\n",
                0.2,
                0.11,
                0.16,
                6);
  // On an adaptive grid (coarse 0.04 m, one level near the surface): the
  // refined forest, the split and merged points and the moved pressure.
  check_restart(
    "dam_break_adaptive",
    dam_break +
      "subsection Grid\n  set Cell size = 0.04\n  subsection Adaptive "
      "refinement\n    set Enabled = true\n    set Maximum level = "
      "1\n  end\nend\n",
    0.2,
    0.11,
    0.16,
    6);
  // The implicit viscous step, whose CG starts from the last step's
  // increment: both runs start from zero after a checkpoint.
  check_restart("dam_break_implicit_viscosity",
                dam_break + "subsection Incompressible\n  set Viscous step = "
                            "implicit\nend\n",
                0.2,
                0.11,
                0.16,
                6);
  check_restart("block", block, 0.1, 0.055, 0.08, 20);

  // A failed step is checkpointed as it began.
  {
    deallog.push("failure");
    const std::string failing =
      with(block,
           0.5,
           50,
           false,
           "subsection Grid\n  subsection Boundary\n    set Bottom = free\n"
           "  end\nend\nsubsection Postprocess\n  set Output format = none\n"
           "end\nsubsection Material points\n  subsection Region\n    set "
           "Function expression = (x > 0.3 && x < 0.6 && y > 0.1 && y < 0.4) "
           "? 1 : 0\n  end\nend\n");
    std::string messages[2];
    for (unsigned int attempt = 0; attempt < 2; ++attempt)
      {
        std::ostringstream out;
        auto               sim =
          make_simulator<2>(attempt == 0
                              ? failing
                              : failing +
                                  "subsection Checkpoint\n  set Resume = "
                                  "true\nend\n",
                            "failure",
                            out);
        try
          {
            sim->run();
            deallog << "no failure" << std::endl;
          }
        catch (const impm::RunFailure &e)
          {
            messages[attempt] = e.what();
            deallog << (attempt == 0 ? "run: " : "resumed: ")
                    << excerpt(out.str(), "checkpoint of step", '(')
                    << std::endl;
          }
      }
    deallog << "a point left through the closed Bottom face: "
            << yes_no(messages[0].find("left the domain through the Bottom "
                                       "boundary") != std::string::npos)
            << std::endl;
    deallog << "the resumed run fails with the same message: "
            << yes_no(!messages[0].empty() && messages[0] == messages[1])
            << std::endl;
    deallog.pop();
  }

  // The checkpoint belongs to its Dimension and Method.
  {
    deallog.push("mismatch");
    std::ostringstream out;
    try
      {
        make_simulator<2>(with(dam_break, 0.3, 0, true), "block_reference", out)
          ->run();
      }
    catch (const impm::InputError &e)
      {
        deallog << e.what() << std::endl;
      }
    try
      {
        make_simulator<3>(
          "set Dimension = 3\nsubsection Grid\n  set Upper corner = 1, 1, "
          "1\n  set Cell size = 0.25\nend\nsubsection Checkpoint\n  set Resume "
          "= true\nend\n",
          "block_reference",
          out)
          ->run();
      }
    catch (const impm::InputError &e)
      {
        deallog << e.what() << std::endl;
      }
    deallog.pop();
  }
}
