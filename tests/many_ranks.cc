// Correctness at many ranks (issue 21, doc/adaptivity_and_parallel.md "Same
// answers"), run on eight ranks (oversubscribed on a small machine): the
// same scene on 1, 4 and 8 ranks gives the same statistics, and a
// checkpoint written on 8 ranks resumes on 3.
//
// Independent reference: the one-rank run. Measure: the largest difference
// of a statistics value from it, relative to its column's largest magnitude
// over the run (tests.h). The explicit block (USL) has no solver: its sums
// change order with the partition only, so the bound is round-off, 1e-13.
// The iMPM dam breaks (on a uniform grid, and adaptive, refined and
// repartitioned as the surface moves) solve the pressure Poisson problem
// with CG to a relative residual of 1e-8 (the default), preconditioned by
// ML, whose aggregates may follow the partition: the runs may then differ by
// the solver's tolerance, and the bound is 1e-6 (100 times it, for its
// growth over the run's 30 to 50 steps; benchmarks/ranks measured 3e-9 to
// 7e-9 over the 190 steps of tests/dam_break_impm_2d.prm). Measured here:
// 1e-15 (block), 4e-14 (dam break) and 3e-14 (adaptive); a
// partition-dependent error, such as the level set's sweeps once had
// (1.2e-3 m), fails it.
//
// The checkpoint: the run to T1 on 8 ranks, whose newest checkpoint is
// dropped (it may be that of its last step, cut short to end at T1), resumed
// on 3 ranks to T, against the uninterrupted 8-rank run. p4est repartitions
// the loaded forest and the points and cell fields travel with their cells;
// bound as above.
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

  /// The first @p n ranks of MPI_COMM_WORLD (MPI_COMM_NULL on the others).
  MPI_Comm
  first_ranks(const unsigned int n)
  {
    MPI_Comm comm;
    MPI_Comm_split(MPI_COMM_WORLD,
                   Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) < n ?
                     0 :
                     MPI_UNDEFINED,
                   0,
                   &comm);
    return comm;
  }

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
    MPI_Comm   one = first_ranks(1), four = first_ranks(4), three = first_ranks(3);
    std::vector<std::string> columns;

    const auto on_1 =
      run_on(with_checkpoint(prm, T, k, false), name + "_1", one, columns);
    const auto on_4 =
      run_on(with_checkpoint(prm, T, k, false), name + "_4", four, columns);
    const auto on_8 = run_on(with_checkpoint(prm, T, k, false),
                             name + "_8",
                             MPI_COMM_WORLD,
                             columns);
    MPI_Barrier(MPI_COMM_WORLD);

    run_on(with_checkpoint(prm, T1, k, false),
           name + "_8to3",
           MPI_COMM_WORLD,
           columns);
    if (root)
      fs::remove_all(name + "_8to3/checkpoint");
    MPI_Barrier(MPI_COMM_WORLD);
    std::string printed;
    const auto  resumed_3 = run_on(with_checkpoint(prm, T, k, true),
                                  name + "_8to3",
                                  three,
                                  columns,
                                  &printed);
    MPI_Barrier(MPI_COMM_WORLD);

    if (root)
      {
        const double d4 = largest_relative_difference(on_1, on_4, columns),
                     d8 = largest_relative_difference(on_1, on_8, columns),
                     d83 =
                       largest_relative_difference(on_8, resumed_3, columns);
        deallog << "bound " << bound << " on the largest relative difference"
                << std::endl;
        deallog << "4 ranks against 1: " << yes_no(d4 <= bound) << std::endl;
        deallog << "8 ranks against 1: " << yes_no(d8 <= bound) << std::endl;
        deallog << "the 3-rank run resumed from the 8-rank checkpoint: "
                << yes_no(printed.find("impm: resuming from") !=
                          std::string::npos)
                << std::endl;
        deallog << "checkpoint on 8 ranks, resumed on 3, against 8 ranks: "
                << yes_no(d83 <= bound) << std::endl;
        std::cout << name << ": 4 vs 1 ranks " << d4 << ", 8 vs 1 " << d8
                  << ", 8->3 vs 8 " << d83 << std::endl;
      }
    for (MPI_Comm *comm : {&one, &four, &three})
      if (*comm != MPI_COMM_NULL)
        MPI_Comm_free(comm);
    deallog.pop();
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  const std::vector<std::string> names = {"block", "dam_break", "dam_break_adaptive"};
  if (Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    for (const std::string &name : names)
      for (const std::string suffix : {"_1", "_4", "_8", "_8to3"})
        fs::remove_all(name + suffix);
  MPI_Barrier(MPI_COMM_WORLD);

  check("block", block, 0.1, 0.055, 20, 1e-13);
  check("dam_break", dam_break, 0.2, 0.11, 6, 1e-6);
  check("dam_break_adaptive",
        dam_break +
          "subsection Grid\n  set Cell size = 0.04\n  subsection Adaptive "
          "refinement\n    set Enabled = true\n    set Maximum level = "
          "1\n  end\nend\n",
        0.2,
        0.11,
        6,
        1e-6);
}
