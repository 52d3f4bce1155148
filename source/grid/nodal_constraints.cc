#include <impm/grid/nodal_constraints.h>

namespace impm
{
  void
  NodalConstraints::reinit(const AffineConstraints<double>   &constraints,
                           const Utilities::MPI::Partitioner &partitioner)
  {
    lines.clear();
    entries.clear();
    ghost_masters = false;
    fallback      = nullptr;
    bool complete = true;
    for (const auto &line : constraints.get_lines())
      {
        if (!partitioner.in_local_range(line.index))
          continue;
        Line l{partitioner.global_to_local(line.index),
               static_cast<unsigned int>(entries.size()),
               0,
               line.inhomogeneity};
        for (const auto &[master, weight] : line.entries)
          {
            if (partitioner.is_ghost_entry(master))
              ghost_masters = true;
            else if (!partitioner.in_local_range(master))
              complete = false;
            if (complete)
              entries.emplace_back(partitioner.global_to_local(master), weight);
          }
        l.end = entries.size();
        lines.push_back(l);
      }
    if (Utilities::MPI::logical_or(!complete,
                                   partitioner.get_mpi_communicator()))
      fallback = &constraints;
    ghost_masters =
      Utilities::MPI::logical_or(ghost_masters,
                                 partitioner.get_mpi_communicator());
  }

  void
  NodalConstraints::distribute_and_import(Vector &vector) const
  {
    vector.zero_out_ghost_values();
    distribute(vector);
    vector.update_ghost_values();
  }

  void
  NodalConstraints::distribute(Vector &vector) const
  {
    for (const auto &[row, value] : prescribed)
      vector.local_element(row) = value;
    if (fallback != nullptr)
      {
        fallback->distribute(vector);
        return;
      }
    if (ghost_masters) // collective: every rank or none
      vector.update_ghost_values();
    for (const Line &line : lines)
      {
        double value = line.inhomogeneity;
        for (unsigned int e = line.begin; e < line.end; ++e)
          value += entries[e].second * vector.local_element(entries[e].first);
        vector.local_element(line.row) = value;
      }
  }
} // namespace impm
