#include <deal.II/base/data_out_base.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <deal.II/numerics/data_out.h>

#include <impm/exceptions.h>
#include <impm/output_writer.h>
#include <impm/particle_properties.h>

#include <cstdio>
#include <fstream>
#include <iomanip>

namespace impm
{
  void
  write_file_atomically(const std::string                         &path,
                        const std::function<void(std::ostream &)> &writer)
  {
    const std::string temporary = path + ".tmp";
    {
      std::ofstream out(temporary);
      if (!out)
        throw OutputError("cannot open " + temporary + " for writing");
      writer(out);
      out.flush();
      if (!out)
        throw OutputError("writing " + temporary + " failed");
    }
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
      throw OutputError("cannot rename " + temporary + " to " + path);
  }

  namespace
  {
    /// Runs @p writer on this rank and turns a failure on any rank into an
    /// OutputError on all, so that no rank waits forever on another.
    void
    collective_write(MPI_Comm comm, const std::function<void()> &writer)
    {
      std::string error;
      try
        {
          writer();
        }
      catch (const OutputError &e)
        {
          error = e.what();
        }
      std::string all;
      for (const auto &e : Utilities::MPI::all_gather(comm, error))
        if (!e.empty())
          all += (all.empty() ? "" : "; ") + e;
      if (!all.empty())
        throw OutputError(all);
    }
  } // namespace

  StatisticsFile::StatisticsFile(const std::string              &path,
                                 const std::vector<std::string> &columns,
                                 MPI_Comm                        comm)
      : path(path)
      , column_names(columns)
      , communicator(comm)
  {}

  void
  StatisticsFile::add_row(const std::vector<double> &values)
  {
    table.push_back(values);
    write();
  }

  void
  StatisticsFile::set_rows(const std::vector<std::vector<double>> &rows)
  {
    table = rows;
    write();
  }

  void
  StatisticsFile::write() const
  {
    collective_write(communicator, [&]() {
      if (Utilities::MPI::this_mpi_process(communicator) != 0)
        return;
      write_file_atomically(path, [&](std::ostream &out) {
        for (unsigned int c = 0; c < column_names.size(); ++c)
          out << (c ? "," : "") << column_names[c];
        out << '\n' << std::setprecision(12);
        for (const auto &row : table)
          {
            for (unsigned int c = 0; c < row.size(); ++c)
              out << (c ? "," : "") << row[c];
            out << '\n';
          }
      });
    });
  }

  namespace
  {
    /// The material points as dim-0 patches, with the fields INTERFACE.md
    /// names.
    template <int dim>
    class ParticlePatches : public DataOutInterface<0, dim>
    {
    public:
      ParticlePatches(const MaterialPoints<dim> &points,
                      const unsigned int         rank)
      {
        using Props               = ParticleProperties<dim>;
        static const char *axes[] = {"x", "y", "z"};
        for (unsigned int d = 0; d < dim; ++d)
          names.push_back("velocity");
        names.push_back("pressure");
        for (unsigned int i = 0; i < Props::n_tensor_components; ++i)
          {
            const auto ij =
              SymmetricTensor<2, dim>::unrolled_to_component_indices(i);
            names.push_back(std::string("stress_") + axes[ij[0]] + axes[ij[1]]);
          }
        names.push_back("material_id");
        names.push_back("rank");
        names.push_back("id");

        patches.reserve(points.handler.n_locally_owned_particles());
        for (const auto &particle : points.handler)
          {
            DataOutBase::Patch<0, dim> patch;
            patch.vertices[0] = particle.get_location();
            patch.patch_index = patches.size();
            const auto props  = particle.get_properties();
            const auto sigma =
              read_symmetric_tensor<dim>(&props[Props::stress]);
            patch.data.reinit(names.size(), 1);
            unsigned int k = 0;
            for (unsigned int d = 0; d < dim; ++d)
              patch.data(k++, 0) = props[Props::velocity + d];
            patch.data(k++, 0) = -trace(sigma) / dim;
            for (unsigned int i = 0; i < Props::n_tensor_components; ++i)
              patch.data(k++, 0) = props[Props::stress + i];
            patch.data(k++, 0) = props[Props::material_id];
            patch.data(k++, 0) = rank;
            patch.data(k++, 0) = particle.get_id();
            patches.push_back(std::move(patch));
          }
      }

    protected:
      const std::vector<DataOutBase::Patch<0, dim>> &
      get_patches() const override
      {
        return patches;
      }
      std::vector<std::string>
      get_dataset_names() const override
      {
        return names;
      }
      std::vector<
        std::tuple<unsigned int,
                   unsigned int,
                   std::string,
                   DataComponentInterpretation::DataComponentInterpretation>>
      get_nonscalar_data_ranges() const override
      {
        if (dim == 1)
          return {};
        return {{0,
                 dim - 1,
                 "velocity",
                 DataComponentInterpretation::component_is_part_of_vector}};
      }

    private:
      std::vector<DataOutBase::Patch<0, dim>> patches;
      std::vector<std::string>                names;
    };

    // zlib's best compression took 60 % of a 2D dam break run with a frame
    // every 20 ms; best speed writes files about as small.
    DataOutBase::VtkFlags
    fast_vtk_flags()
    {
      DataOutBase::VtkFlags flags;
      flags.compression_level = DataOutBase::VtkFlags::best_speed;
      return flags;
    }

    std::string
    piece_name(const std::string &base, const unsigned int rank)
    {
      return base + "." + Utilities::int_to_string(rank, 4) + ".vtu";
    }

    template <typename Writer>
    void
    write_pieces_and_record(const std::string &directory,
                            const std::string &base,
                            MPI_Comm           comm,
                            const Writer      &writer)
    {
      const unsigned int rank = Utilities::MPI::this_mpi_process(comm);
      collective_write(comm, [&]() {
        write_file_atomically(directory + "/" + piece_name(base, rank),
                              [&](std::ostream &out) {
                                writer.write_vtu(out);
                              });
      });
      collective_write(comm, [&]() {
        if (rank != 0)
          return;
        std::vector<std::string> pieces;
        for (unsigned int r = 0; r < Utilities::MPI::n_mpi_processes(comm); ++r)
          pieces.push_back(piece_name(base, r));
        write_file_atomically(directory + "/" + base + ".pvtu",
                              [&](std::ostream &out) {
                                writer.write_pvtu_record(out, pieces);
                              });
      });
    }
  } // namespace

  template <int dim>
  OutputWriter<dim>::OutputWriter(const std::string &directory, MPI_Comm comm)
      : directory(directory)
      , communicator(comm)
  {}

  template <int dim>
  void
  OutputWriter<dim>::write_particles(const std::string         &base,
                                     const MaterialPoints<dim> &points) const
  {
    ParticlePatches<dim> patches(points,
                                 Utilities::MPI::this_mpi_process(
                                   communicator));
    patches.set_flags(fast_vtk_flags());
    write_pieces_and_record(directory, base, communicator, patches);
  }

  template <int dim>
  void
  OutputWriter<dim>::write_grid(const std::string         &base,
                                const BackgroundGrid<dim> &grid,
                                const ExplicitMPM<dim>    &mpm,
                                const LevelSet<dim>       *level_set,
                                const std::vector<double> *pressure) const
  {
    DataOut<dim> data_out;
    data_out.attach_dof_handler(grid.dof_handler);
    std::vector<DataComponentInterpretation::DataComponentInterpretation>
      interpretation(dim,
                     DataComponentInterpretation::component_is_part_of_vector);
    data_out.add_data_vector(mpm.velocity_new,
                             std::vector<std::string>(dim, "velocity"),
                             DataOut<dim>::type_dof_data,
                             interpretation);
    data_out.add_data_vector(mpm.mass,
                             std::vector<std::string>(dim, "nodal_mass"),
                             DataOut<dim>::type_dof_data,
                             interpretation);
    const auto   &tria = grid.get_triangulation();
    Vector<float> level(tria.n_active_cells()), rank(tria.n_active_cells());
    for (const auto &cell : tria.active_cell_iterators())
      if (cell->is_locally_owned())
        {
          level[cell->active_cell_index()] = cell->level();
          rank[cell->active_cell_index()]  = cell->subdomain_id();
        }
    data_out.add_data_vector(level,
                             "refinement_level",
                             DataOut<dim>::type_cell_data);
    data_out.add_data_vector(rank, "rank", DataOut<dim>::type_cell_data);
    Vector<double> p, phi, type;
    if (level_set != nullptr && pressure != nullptr)
      {
        p.reinit(tria.n_active_cells());
        phi.reinit(tria.n_active_cells());
        type.reinit(tria.n_active_cells());
        for (const auto &cell : tria.active_cell_iterators())
          if (cell->is_locally_owned())
            {
              const unsigned int c = cell->active_cell_index();
              p[c]    = c < pressure->size() ? (*pressure)[c] : 0.;
              phi[c]  = c < level_set->phi.size() ? level_set->phi[c] : 0.;
              type[c] = c < level_set->type.size() ?
                          static_cast<double>(level_set->type[c]) :
                          0.;
            }
        data_out.add_data_vector(p, "pressure", DataOut<dim>::type_cell_data);
        data_out.add_data_vector(phi,
                                 "level_set",
                                 DataOut<dim>::type_cell_data);
        data_out.add_data_vector(type,
                                 "cell_type",
                                 DataOut<dim>::type_cell_data);
      }
    data_out.build_patches(grid.mapping);
    data_out.set_flags(fast_vtk_flags());
    write_pieces_and_record(directory, base, communicator, data_out);
  }

  template <int dim>
  void
  OutputWriter<dim>::write(const double               time,
                           const BackgroundGrid<dim> &grid,
                           const MaterialPoints<dim> &points,
                           const ExplicitMPM<dim>    &mpm,
                           const LevelSet<dim>       *level_set,
                           const std::vector<double> *pressure)
  {
    const std::string number = Utilities::int_to_string(counter++, 5);
    write_particles("particles_" + number, points);
    write_grid("grid_" + number, grid, mpm, level_set, pressure);
    particle_records.emplace_back(time, "particles_" + number + ".pvtu");
    grid_records.emplace_back(time, "grid_" + number + ".pvtu");
    collective_write(communicator, [&]() {
      if (Utilities::MPI::this_mpi_process(communicator) != 0)
        return;
      write_file_atomically(directory + "/particles.pvd",
                            [&](std::ostream &out) {
                              DataOutBase::write_pvd_record(out,
                                                            particle_records);
                            });
      write_file_atomically(directory + "/grid.pvd", [&](std::ostream &out) {
        DataOutBase::write_pvd_record(out, grid_records);
      });
    });
  }

  template class OutputWriter<1>;
  template class OutputWriter<2>;
  template class OutputWriter<3>;
} // namespace impm
