// Checkpoint and restart across rank counts (doc/checkpoint.md), run on two
// ranks only: a checkpoint written on one rank resumes on two, and one
// written on two resumes on one. p4est repartitions the loaded forest and
// the points and cell fields travel with their cells.
//
// For the explicit block (USL) and the iMPM dam break of checkpoint_restart
// (AMG-preconditioned CG) with the particle and the advected surface (whose
// level set travels with the cells), each case is compared with the
// uninterrupted run on the rank count of its first half: the largest
// difference of a statistics value relative to its column's largest
// magnitude must stay below 1e-13. The uninterrupted one- and two-rank runs
// differ by round-off (the order of the sums), and that difference is
// checked against the same bound, as the scale the restarts are measured
// against. Measured: 1.0e-15 (block) and 0 (dam breaks) for the
// uninterrupted runs, 1.1e-15 and 0 for the restarts. (A resumed dam break
// whose pressure started CG from 0 instead of the checkpointed field
// differs by 3e-12.)
#include <impm/core/exceptions.h>

#include <filesystem>

#include "tests.h"

namespace fs = std::filesystem;

namespace
{
  const std::string dam_break = small_dam_break + R"(
subsection Postprocess
  set Output interval        = 0.02
  set Output format          = none
  set List of postprocessors = energy, front position, fluid statistics, point displacement
  subsection Point displacement
    set Points = 0.58, 0.38
  end
end
)";

  const std::string block = small_block + R"(
subsection Postprocess
  set Output interval        = 0.02
  set Output format          = none
  set List of postprocessors = energy, point displacement
  subsection Point displacement
    set Points = 0.3, 0.5; 0.45, 0.65
  end
end
)";

  void
  check(const std::string &name,
        const std::string &prm,
        const double       T,
        const double       T1,
        const unsigned int k,
        const double       bound)
  {
    deallog.push(name);
    const bool root = Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0;
    MPI_Comm   one;
    MPI_Comm_split(MPI_COMM_WORLD, root ? 0 : MPI_UNDEFINED, 0, &one);
    std::vector<std::string> columns;

    const auto ref_1 = run_on(with_checkpoint(prm, T, k, false), name + "_1", one, columns);
    const auto ref_2 =
      run_on(with_checkpoint(prm, T, k, false), name + "_2", MPI_COMM_WORLD, columns);
    MPI_Barrier(MPI_COMM_WORLD);

    // The newest checkpoint of a run to T1 may be that of its last step,
    // cut short to end at T1; the one before is a step of the full run.
    const auto drop_newest = [&](const std::string &folder) {
      if (root)
        fs::remove_all(folder + "/checkpoint");
      MPI_Barrier(MPI_COMM_WORLD);
    };
    // Written on one rank, resumed on two.
    run_on(with_checkpoint(prm, T1, k, false), name + "_1to2", one, columns);
    drop_newest(name + "_1to2");
    const auto resumed_2 =
      run_on(with_checkpoint(prm, T, k, true), name + "_1to2", MPI_COMM_WORLD, columns);
    // Written on two ranks, resumed on one.
    run_on(with_checkpoint(prm, T1, k, false), name + "_2to1", MPI_COMM_WORLD, columns);
    drop_newest(name + "_2to1");
    const auto resumed_1 =
      run_on(with_checkpoint(prm, T, k, true), name + "_2to1", one, columns);
    MPI_Barrier(MPI_COMM_WORLD);

    if (root)
      {
        deallog << "bound " << bound << " on the largest relative difference"
                << std::endl;
        deallog << "uninterrupted, 1 rank against 2: "
                << yes_no(largest_relative_difference(ref_1, ref_2, columns) <= bound)
                << std::endl;
        deallog << "checkpoint on 1 rank, resumed on 2, against 1 rank: "
                << yes_no(largest_relative_difference(ref_1, resumed_2, columns) <= bound)
                << std::endl;
        deallog << "checkpoint on 2 ranks, resumed on 1, against 2 ranks: "
                << yes_no(largest_relative_difference(ref_2, resumed_1, columns) <= bound)
                << std::endl;
        std::cout << name << ": 1 vs 2 ranks "
                  << largest_relative_difference(ref_1, ref_2, columns) << ", 1->2 "
                  << largest_relative_difference(ref_1, resumed_2, columns) << ", 2->1 "
                  << largest_relative_difference(ref_2, resumed_1, columns) << std::endl;
        MPI_Comm_free(&one);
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
    for (const std::string name :
         {"block", "dam_break", "dam_break_advected", "dam_break_adaptive"})
      for (const std::string suffix : {"_1", "_2", "_1to2", "_2to1"})
        fs::remove_all(name + suffix);
  MPI_Barrier(MPI_COMM_WORLD);

  check("block", block, 0.1, 0.055, 20, 1e-13);
  check("dam_break", dam_break, 0.2, 0.11, 6, 1e-13);
  check("dam_break_advected",
        dam_break +
          "subsection Incompressible\n  set Free surface = advected level "
          "set\nend\n",
        0.2,
        0.11,
        6,
        1e-13);
  check("dam_break_adaptive",
        dam_break +
          "subsection Grid\n  set Cell size = 0.04\n  subsection Adaptive "
          "refinement\n    set Enabled = true\n    set Maximum level = "
          "1\n  end\nend\n",
        0.2,
        0.11,
        6,
        1e-13);
}
