#include <deal.II/base/utilities.h>

#include <deal.II/distributed/cell_data_transfer.templates.h>

#include <deal.II/numerics/adaptation_strategies.h>

#include <impm/grid/cell_field_transfer.h>

namespace impm
{
  template <int dim>
  CellFieldTransfer<dim>::CellFieldTransfer(
    const parallel::distributed::Triangulation<dim> &triangulation)
      : triangulation(triangulation)
      , transfer(triangulation,
                 /*transfer_variable_size_data=*/false,
                 &AdaptationStrategies::Refinement::preserve<dim, dim, double>,
                 &AdaptationStrategies::Coarsening::mean<dim, dim, double>)
  {}

  template <int dim>
  void
  CellFieldTransfer<dim>::prepare_for_coarsening_and_refinement(
    const std::vector<std::vector<double> *> &fields)
  {
    attached = fields;
    if (attached.empty())
      return;
    const std::vector<const std::vector<double> *> in(attached.begin(),
                                                      attached.end());
    transfer.prepare_for_coarsening_and_refinement(in);
  }

  template <int dim>
  void
  CellFieldTransfer<dim>::unpack()
  {
    if (attached.empty())
      return;
    for (std::vector<double> *field : attached)
      field->assign(triangulation.n_active_cells(), 0.);
    transfer.unpack(attached);
    attached.clear();
  }

  template <int dim>
  void
  CellFieldTransfer<dim>::prepare_for_serialization(
    const std::vector<std::vector<double>> &fields)
  {
    if (fields.empty())
      return;
    std::vector<const std::vector<double> *> in;
    for (const auto &field : fields)
      in.push_back(&field);
    transfer.prepare_for_serialization(in);
  }

  template <int dim>
  void
  CellFieldTransfer<dim>::deserialize(std::vector<std::vector<double>> &fields)
  {
    if (fields.empty())
      return;
    std::vector<std::vector<double> *> out;
    for (auto &field : fields)
      {
        field.assign(triangulation.n_active_cells(), 0.);
        out.push_back(&field);
      }
    transfer.deserialize(out);
  }

  template <int dim>
  std::size_t
  CellFieldTransfer<dim>::bytes_per_cell(const unsigned int n_fields)
  {
    // CellDataTransfer packs one field as the value, several as a vector.
    return n_fields == 1 ?
             Utilities::pack(0., /*allow_compression=*/false).size() :
             Utilities::pack(std::vector<double>(n_fields),
                             /*allow_compression=*/false)
               .size();
  }

  template class CellFieldTransfer<1>;
  template class CellFieldTransfer<2>;
  template class CellFieldTransfer<3>;
} // namespace impm
