#pragma once

#include <deal.II/base/partitioner.h>

#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/la_parallel_vector.h>

#include <utility>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * An AffineConstraints object in the local storage of the nodal vectors
   * (locally owned, then ghost entries, as the vectors of BackgroundGrid's
   * dofs): distribute() visits the constrained entries only. deal.II's
   * AffineConstraints::distribute() of a distributed vector imports the
   * whole vector into a ghosted copy first, so its cost grows with the grid
   * rather than the constraints: several times the particle work of a step
   * when a scene fills a small part of its box (doc/performance.md).
   */
  class NodalConstraints
  {
  public:
    using Vector = LinearAlgebra::distributed::Vector<double>;

    /// The lines of @p constraints whose constrained entry is locally
    /// owned, in local indices of @p partitioner.
    void
    reinit(const AffineConstraints<double>   &constraints,
           const Utilities::MPI::Partitioner &partitioner);

    /// What AffineConstraints::distribute(@p vector) does: every locally
    /// owned constrained entry set from its masters and inhomogeneity. The
    /// owned entries must be current; the ghost entries are updated first
    /// when a master is a ghost, and are not updated afterwards.
    void
    distribute(Vector &vector) const;
    /// distribute() after an update of @p vector's owned entries: its ghost
    /// entries zeroed first and imported after, so that all of them hold
    /// the conditions (the velocity conditions after each nodal update).
    void
    distribute_and_import(Vector &vector) const;

    /// Entries (local index of a locally owned entry, value) that
    /// distribute() sets first, before the lines, so that a line may read
    /// them as masters: the inflow faces' velocities, which change with
    /// time and are not lines of the AffineConstraints (a closed
    /// AffineConstraints object folds a master's inhomogeneity into the
    /// lines that read it).
    void
    set_prescribed_values(std::vector<std::pair<unsigned int, double>> values)
    {
      prescribed = std::move(values);
    }

  private:
    struct Line
    {
      unsigned int row;
      unsigned int begin, end; // into entries
      double       inhomogeneity;
    };
    std::vector<Line>                            lines;
    std::vector<std::pair<unsigned int, double>> entries;
    std::vector<std::pair<unsigned int, double>> prescribed;
    bool                                         ghost_masters = false;
    /// A master outside the locally relevant entries: deal.II's distribute.
    const AffineConstraints<double> *fallback = nullptr;
  };
} // namespace impm
