#pragma once

#include <deal.II/distributed/cell_data_transfer.h>
#include <deal.II/distributed/tria.h>

#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * Cell fields (one double per active cell, indexed by the active cell
   * index) that are state and move with their cells: through a refinement
   * with its repartitioning, and through a checkpoint, both by deal.II's
   * parallel::distributed::CellDataTransfer. A coarsened cell takes the
   * mean of its children, refined children their parent's value
   * (doc/adaptivity_and_parallel.md). The one place where cell fields are
   * attached to the forest; the points go with the ParticleHandler's own
   * transfer.
   */
  template <int dim>
  class CellFieldTransfer
  {
  public:
    explicit CellFieldTransfer(
      const parallel::distributed::Triangulation<dim> &triangulation);

    /// Before execute_coarsening_and_refinement(): attaches @p fields,
    /// which unpack() fills anew after it. Nothing with no fields.
    void
    prepare_for_coarsening_and_refinement(
      const std::vector<std::vector<double> *> &fields);

    /// After execute_coarsening_and_refinement(): the fields of
    /// prepare_for_coarsening_and_refinement(), sized to the new active
    /// cells, with the values of their cells.
    void
    unpack();

    /// Before Triangulation::save(): attaches @p fields to the forest's
    /// file.
    void
    prepare_for_serialization(const std::vector<std::vector<double>> &fields);

    /// After Triangulation::load() (and after the points' deserialize(),
    /// the order of prepare_for_serialization()): @p fields, sized to the
    /// active cells, with the values stored for their cells.
    void
    deserialize(std::vector<std::vector<double>> &fields);

    /// The bytes a cell holds in the forest's fixed-size data file with
    /// @p n_fields fields (for checking a checkpoint before reading it).
    static std::size_t
    bytes_per_cell(const unsigned int n_fields);

  private:
    const parallel::distributed::Triangulation<dim> &triangulation;
    parallel::distributed::CellDataTransfer<dim, dim, std::vector<double>>
                                      transfer;
    std::vector<std::vector<double> *> attached;
  };
} // namespace impm
