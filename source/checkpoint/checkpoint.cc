#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <deal.II/distributed/tria.h>

#include <impm/checkpoint/checkpoint.h>
#include <impm/core/exceptions.h>
#include <impm/core/phase_timer.h>
#include <impm/core/file_tools.h>

#include <boost/archive/text_iarchive.hpp>
#include <boost/archive/text_oarchive.hpp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace impm
{
  namespace
  {
    const char *const format_tag = "impm-checkpoint 2";

    /// The names of the checkpoint folders, newest first.
    const char *const folders[] = {"checkpoint", "checkpoint.prev"};

    /// Runs @p action on rank 0 and turns a failure into an exception of
    /// type E on every rank.
    template <typename E, typename F>
    void
    on_root(MPI_Comm comm, const F &action)
    {
      std::string error;
      if (Utilities::MPI::this_mpi_process(comm) == 0)
        try
          {
            action();
          }
        catch (const std::exception &e)
          {
            error = e.what();
            if (error.empty())
              error = "unknown error";
          }
      error = Utilities::MPI::broadcast(comm, error, 0);
      if (!error.empty())
        throw E(error);
    }

    /// A complete checkpoint folder: the state file ends with "end" and the
    /// forest is there.
    bool
    is_complete(const std::string &folder)
    {
      namespace fs = std::filesystem;
      if (!fs::is_regular_file(folder + "/triangulation") ||
          !fs::is_regular_file(folder + "/triangulation.info"))
        return false;
      std::ifstream in(folder + "/state.txt");
      std::string   line, last;
      if (!std::getline(in, line) || line != format_tag)
        return false;
      while (std::getline(in, line))
        last = line;
      return last == "end";
    }
  } // namespace

  template <int dim>
  void
  Checkpoint<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Checkpoint");
    prm.declare_entry(
      "Interval",
      "0",
      Patterns::Integer(0),
      "Write a checkpoint of the whole state every this many steps (0: "
      "none) to the folder checkpoint/ of the output directory, keeping the "
      "previous one as checkpoint.prev/. With checkpoints on, a run that "
      "fails writes the state at the start of the failed step. Dimension 2 "
      "and 3 only.");
    prm.declare_entry(
      "Resume",
      "false",
      Patterns::Bool(),
      "Continue from the newest complete checkpoint in the output directory "
      "(on any number of ranks) instead of seeding; statistics.csv and the "
      "PVD records continue from it. The run must have the Dimension, "
      "Method, grid and postprocessors of the checkpoint.");
    prm.leave_subsection();
  }

  template <int dim>
  void
  Checkpoint<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Checkpoint");
    interval                     = prm.get_integer("Interval");
    resume                       = prm.get_bool("Resume");
    const std::string interval_s = prm.get("Interval");
    prm.leave_subsection();
    // The serial 1D triangulation has no p4est save/load.
    if (dim == 1 && interval > 0)
      throw InputError("Checkpoint/Interval = " + interval_s +
                       " is not allowed with Dimension = 1: checkpoints "
                       "need the distributed grid of Dimension 2 and 3; "
                       "in 1D it must be 0.");
    if (dim == 1 && resume)
      throw InputError("Checkpoint/Resume = true is not allowed with "
                       "Dimension = 1 (there are no 1D checkpoints); in 1D "
                       "it must be false.");
  }

  template <int dim>
  void
  Checkpoint<dim>::write(const Contents      &contents,
                         BackgroundGrid<dim> &grid,
                         MaterialPoints<dim> &points,
                         const std::string   &directory)
  {
    const double   start        = wall_clock();
    const MPI_Comm comm         = grid.communicator;
    namespace fs                = std::filesystem;
    const std::string temporary = directory + "/checkpoint.tmp";
    const std::string current   = directory + "/" + folders[0];
    const std::string previous  = directory + "/" + folders[1];

    on_root<OutputError>(comm, [&]() {
      fs::remove_all(temporary);
      fs::create_directories(temporary);
    });

    auto *tria = dynamic_cast<parallel::distributed::Triangulation<dim> *>(
      &grid.get_triangulation());
    Assert(tria != nullptr, ExcInternalError());
    points.handler.prepare_for_serialization();
    const auto &fields = contents.cell_fields;
    if (!fields.empty())
      tria->register_data_attach(
        [&fields](const typename Triangulation<dim>::cell_iterator &cell,
                  const typename Triangulation<dim>::CellStatus) {
          std::vector<char> buffer(fields.size() * sizeof(double));
          for (unsigned int f = 0; f < fields.size(); ++f)
            std::memcpy(buffer.data() + f * sizeof(double),
                        &fields[f][cell->active_cell_index()],
                        sizeof(double));
          return buffer;
        },
        /*returns_variable_size_data=*/false);
    tria->save(temporary + "/triangulation");

    // The handler's own counters (next free id, ...), boost-serialized as
    // ParticleHandler::deserialize() expects.
    std::ostringstream archive_text;
    {
      boost::archive::text_oarchive archive(archive_text);
      archive << points.handler;
    }
    SavedState with_archive = contents.state;
    with_archive.set("n_cell_fields", double(fields.size()));
    with_archive.set_string("particles", archive_text.str());
    const std::string text = with_archive.serialize(format_tag);

    on_root<OutputError>(comm, [&]() {
      write_file_atomically(temporary + "/state.txt", [&](std::ostream &out) {
        out << text;
      });
      // Newest to current, the one before to previous; at every moment one
      // complete checkpoint exists.
      // (An incomplete current one, which a resumed run did not read, is
      // dropped and the previous one kept.)
      if (is_complete(current))
        {
          fs::remove_all(previous);
          fs::rename(current, previous);
        }
      else
        fs::remove_all(current);
      fs::rename(temporary, current);
    });

    if (Utilities::MPI::this_mpi_process(comm) == 0)
      {
        last_size = 0;
        for (const auto &entry : fs::directory_iterator(current))
          if (entry.is_regular_file())
            last_size += entry.file_size();
      }
    ++n_written;
    last_write_time = wall_clock() - start;
  }

  template <int dim>
  SavedState
  Checkpoint<dim>::read_state(const std::string &directory,
                              MPI_Comm           comm)
  {
    std::string folder, text;
    if (Utilities::MPI::this_mpi_process(comm) == 0)
      for (const char *name : folders)
        if (is_complete(directory + "/" + name))
          {
            folder = directory + "/" + name;
            std::ifstream     in(folder + "/state.txt");
            std::stringstream buffer;
            buffer << in.rdbuf();
            text = buffer.str();
            break;
          }
    folder = Utilities::MPI::broadcast(comm, folder, 0);
    text   = Utilities::MPI::broadcast(comm, text, 0);
    if (folder.empty())
      throw InputError(
        "Checkpoint/Resume = true, but the output directory " + directory +
        " holds no complete checkpoint (checkpoint/ or checkpoint.prev/ "
        "with state.txt and triangulation); write one first with "
        "Checkpoint/Interval > 0 and Resume = false, or set Resume = false.");
    resumed_from = folder;
    return SavedState::deserialize(text, folder);
  }

  template <int dim>
  std::vector<std::vector<double>>
  Checkpoint<dim>::load_forest(BackgroundGrid<dim> &grid,
                               MaterialPoints<dim> &points,
                               CellTable<dim>      &cells,
                               const SavedState    &state,
                               const unsigned int   n_cell_fields)
  {
    // The forest on the coarse box, the points and cell fields with it.
    grid.create_triangulation(/*refine=*/false);
    points.initialize(grid);
    auto *tria = dynamic_cast<parallel::distributed::Triangulation<dim> *>(
      &grid.get_triangulation());
    Assert(tria != nullptr, ExcInternalError());
    tria->load(resumed_from + "/triangulation");
    {
      std::istringstream            in(state.get_string("particles"));
      boost::archive::text_iarchive archive(in);
      archive >> points.handler;
    }
    points.handler.deserialize();
    points.handler.update_cached_numbers();

    std::vector<std::vector<double>> fields(
      n_cell_fields, std::vector<double>(tria->n_active_cells(), 0.));
    if (n_cell_fields > 0)
      {
        // As ParticleHandler::deserialize() does: register again to get the
        // handle the data was saved with.
        const unsigned int handle = tria->register_data_attach(
          [](const typename Triangulation<dim>::cell_iterator &,
             const typename Triangulation<dim>::CellStatus) {
            return std::vector<char>();
          },
          /*returns_variable_size_data=*/false);
        tria->notify_ready_to_unpack(
          handle,
          [&fields](
            const typename Triangulation<dim>::cell_iterator &cell,
            const typename Triangulation<dim>::CellStatus,
            const boost::iterator_range<std::vector<char>::const_iterator>
              &data) {
            AssertDimension(data.size(), fields.size() * sizeof(double));
            for (unsigned int f = 0; f < fields.size(); ++f)
              std::memcpy(&fields[f][cell->active_cell_index()],
                          &*data.begin() + f * sizeof(double),
                          sizeof(double));
          });
        cells.update(grid);
        for (auto &field : fields)
          cells.exchange_to_ghosts(field);
      }
    grid.setup_dofs();
    return fields;
  }

  template class Checkpoint<1>;
  template class Checkpoint<2>;
  template class Checkpoint<3>;
} // namespace impm
