#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <deal.II/distributed/tria.h>

#include <impm/checkpoint/checkpoint.h>
#include <impm/checkpoint/saved_state.h>
#include <impm/core/exceptions.h>
#include <impm/core/phase_timer.h>
#include <impm/core/simulator.h>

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
    const char *const format_tag = "impm-checkpoint 1";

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

    std::string
    method_name(const int method)
    {
      return method == 1 ? "iMPM" : (method == 2 ? "WCMPM" : "explicit");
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
  typename Checkpoint<dim>::State
  Checkpoint<dim>::collect(const Simulator<dim> &sim) const
  {
    State s;
    auto &n             = s.numbers;
    n["dimension"]      = {double(dim)};
    n["method"]         = {double(static_cast<int>(sim.method))};
    n["n_properties"]   = {double(ParticleProperties<dim>::n_properties)};
    n["lower_corner"]   = {};
    n["upper_corner"]   = {};
    n["cells_per_axis"] = {};
    for (unsigned int d = 0; d < dim; ++d)
      {
        n["lower_corner"].push_back(sim.grid.lower_corner[d]);
        n["upper_corner"].push_back(sim.grid.upper_corner[d]);
        n["cells_per_axis"].push_back(sim.grid.n_cells_per_direction[d]);
      }

    n["time"]                = {sim.time};
    n["step"]                = {double(sim.step)};
    n["dt"]                  = {sim.dt};
    n["next_output"]         = {sim.next_output};
    n["wall_time"]           = {wall_clock() - sim.start_wall_time};
    n["stepping_wall_time"]  = {sim.stepping_wall_time};
    n["particle_steps"]      = {double(sim.particle_steps)};
    n["smallest_dt"]         = {sim.smallest_dt};
    n["largest_dt"]          = {sim.largest_dt};
    n["time_step_wall_time"] = {sim.time_step_wall_time};
    n["limit_counts"]        = {};
    for (const auto c : sim.limit_counts)
      n["limit_counts"].push_back(double(c));
    n["n_removed"]              = {double(sim.points.n_removed_total)};
    n["moved_since_compaction"] = {double(sim.points.moved_since_compaction)};
    n["previous_dt"]            = {sim.mpm->previous_dt};

    if (sim.impm)
      {
        const auto &impm                = *sim.impm;
        n["largest_acceleration"]       = {impm.largest_acceleration};
        n["divergence_ratio_max"]       = {impm.divergence_ratio_max};
        n["divergence_ratio_sum"]       = {impm.divergence_ratio_sum};
        n["last_divergence_ratio"]      = {impm.last_divergence_ratio};
        n["n_divergence_ratios"]        = {double(impm.n_divergence_ratios)};
        n["n_shortened_steps"]          = {double(impm.n_shortened_steps)};
        n["surface_initialized"]        = {double(impm.surface_initialized)};
        n["n_advections"]               = {double(impm.n_advections)};
        n["level_set_time"]             = {impm.level_set_time};
        n["pressure_time"]              = {impm.pressure_time};
        n["transfer_time"]              = {impm.transfer_time};
        const auto &pp                  = impm.pressure_problem;
        n["pressure_assembly_time"]     = {pp.assembly_time};
        n["pressure_setup_time"]        = {pp.setup_time};
        n["pressure_cg_time"]           = {pp.cg_time};
        n["pressure_total_iterations"]  = {double(pp.total_iterations)};
        n["pressure_total_fluid_cells"] = {double(pp.total_fluid_cells)};
        n["pressure_n_solves"]          = {double(pp.n_solves)};
        n["pressure_n_setups"]          = {double(pp.n_setups)};
        n["pressure_last_iterations"]   = {double(pp.last_iterations)};

        // The cell fields: the pressure is the next solve's initial guess,
        // phi and the cell types the advected surface.
        const unsigned int n_cells =
          sim.grid.get_triangulation().n_active_cells();
        s.cell_fields.assign(3, std::vector<double>(n_cells, 0.));
        const auto &p = impm.pressure_problem.pressure;
        for (unsigned int c = 0; c < n_cells && c < p.size(); ++c)
          s.cell_fields[0][c] = p[c];
        for (unsigned int c = 0; c < n_cells && c < sim.level_set.phi.size();
             ++c)
          s.cell_fields[1][c] = sim.level_set.phi[c];
        for (unsigned int c = 0; c < n_cells && c < sim.level_set.type.size();
             ++c)
          s.cell_fields[2][c] = static_cast<double>(sim.level_set.type[c]);
      }
    n["n_cell_fields"] = {double(s.cell_fields.size())};

    // Output: the statistics rows so far, the frame records, and the
    // postprocessors' state, each saved by its owner under its own names.
    SavedState saved;
    if (sim.statistics)
      sim.statistics->save(saved);
    if (sim.writer)
      sim.writer->save(saved);
    sim.postprocessors.save(saved);
    s.numbers.insert(saved.numbers.begin(), saved.numbers.end());
    s.strings.insert(saved.strings.begin(), saved.strings.end());
    return s;
  }

  template <int dim>
  void
  Checkpoint<dim>::apply(const State &s, Simulator<dim> &sim) const
  {
    const auto get =
      [&](const std::string &name) -> const std::vector<double> & {
      const auto it = s.numbers.find(name);
      if (it == s.numbers.end())
        throw InputError("the checkpoint " + resumed_from +
                         " lacks the entry <" + name + ">.");
      return it->second;
    };
    const auto one = [&](const std::string &name) {
      const auto &v = get(name);
      if (v.size() != 1)
        throw InputError("the checkpoint " + resumed_from + ": entry <" + name +
                         "> has " + std::to_string(v.size()) +
                         " values, not 1.");
      return v[0];
    };
    sim.time               = one("time");
    sim.step               = static_cast<unsigned long long>(one("step"));
    sim.dt                 = one("dt");
    sim.next_output        = one("next_output");
    sim.stepping_wall_time = one("stepping_wall_time");
    sim.particle_steps = static_cast<unsigned long long>(one("particle_steps"));
    sim.smallest_dt    = one("smallest_dt");
    sim.largest_dt     = one("largest_dt");
    sim.time_step_wall_time = one("time_step_wall_time");
    const auto &limits      = get("limit_counts");
    for (unsigned int i = 0; i < sim.limit_counts.size() && i < limits.size();
         ++i)
      sim.limit_counts[i] = static_cast<unsigned long long>(limits[i]);
    sim.points.n_removed_total =
      static_cast<unsigned long long>(one("n_removed"));
    sim.points.moved_since_compaction =
      static_cast<unsigned long long>(one("moved_since_compaction"));
    sim.mpm->previous_dt = one("previous_dt");

    if (sim.impm)
      {
        auto &impm                 = *sim.impm;
        impm.largest_acceleration  = one("largest_acceleration");
        impm.divergence_ratio_max  = one("divergence_ratio_max");
        impm.divergence_ratio_sum  = one("divergence_ratio_sum");
        impm.last_divergence_ratio = one("last_divergence_ratio");
        impm.n_divergence_ratios   = one("n_divergence_ratios");
        impm.n_shortened_steps     = one("n_shortened_steps");
        impm.surface_initialized   = one("surface_initialized") != 0;
        impm.n_advections          = one("n_advections");
        impm.level_set_time        = one("level_set_time");
        impm.pressure_time         = one("pressure_time");
        impm.transfer_time         = one("transfer_time");
        auto &pp                   = impm.pressure_problem;
        pp.assembly_time           = one("pressure_assembly_time");
        pp.setup_time              = one("pressure_setup_time");
        pp.cg_time                 = one("pressure_cg_time");
        pp.total_iterations        = one("pressure_total_iterations");
        pp.total_fluid_cells       = one("pressure_total_fluid_cells");
        pp.n_solves                = one("pressure_n_solves");
        pp.n_setups                = one("pressure_n_setups");
        pp.last_iterations         = one("pressure_last_iterations");

        const unsigned int n_cells =
          sim.grid.get_triangulation().n_active_cells();
        AssertDimension(s.cell_fields.size(), 3);
        pp.pressure       = s.cell_fields[0];
        sim.level_set.phi = s.cell_fields[1];
        sim.level_set.type.resize(n_cells);
        for (unsigned int c = 0; c < n_cells; ++c)
          sim.level_set.type[c] =
            s.cell_fields[2][c] > 0.5 ? CellType::fluid : CellType::air;
      }
  }

  template <int dim>
  std::string
  Checkpoint<dim>::serialize(const State &s)
  {
    std::ostringstream out;
    out << format_tag << '\n';
    char buffer[32];
    for (const auto &[name, values] : s.numbers)
      {
        out << "n " << name << ' ' << values.size();
        for (const double v : values)
          {
            std::snprintf(buffer, sizeof(buffer), " %.17g", v);
            out << buffer;
          }
        out << '\n';
      }
    for (const auto &[name, text] : s.strings)
      {
        std::string line = text;
        for (char &c : line) // one line each (archives are whitespace-split)
          if (c == '\n')
            c = ' ';
        out << "s " << name << ' ' << line << '\n';
      }
    out << "end\n";
    return out.str();
  }

  template <int dim>
  typename Checkpoint<dim>::State
  Checkpoint<dim>::deserialize(const std::string &text, const std::string &file)
  {
    State              s;
    std::istringstream in(text);
    std::string        line;
    std::getline(in, line); // format tag, checked by is_complete()
    unsigned int line_number = 1;
    while (std::getline(in, line) && line != "end")
      {
        ++line_number;
        const auto bad = [&]() {
          return InputError("the checkpoint file " + file + ", line " +
                            std::to_string(line_number) +
                            " is not readable: <" + line.substr(0, 60) + ">");
        };
        if (line.size() < 3 || line[1] != ' ')
          throw bad();
        const auto        name_end = line.find(' ', 2);
        const std::string name     = line.substr(2, name_end - 2);
        if (line[0] == 's')
          s.strings[name] =
            name_end == std::string::npos ? "" : line.substr(name_end + 1);
        else if (line[0] == 'n' && name_end != std::string::npos)
          {
            const char         *p     = line.c_str() + name_end + 1;
            char               *end   = nullptr;
            const auto          count = std::strtoul(p, &end, 10);
            std::vector<double> values(count);
            for (auto &v : values)
              {
                p = end;
                v = std::strtod(p, &end);
                if (end == p)
                  throw bad();
              }
            s.numbers[name] = std::move(values);
          }
        else
          throw bad();
      }
    return s;
  }

  template <int dim>
  void
  Checkpoint<dim>::write_state(const State &state, Simulator<dim> &sim)
  {
    const double   start        = wall_clock();
    const MPI_Comm comm         = sim.communicator;
    namespace fs                = std::filesystem;
    const std::string directory = sim.output_directory;
    const std::string temporary = directory + "/checkpoint.tmp";
    const std::string current   = directory + "/" + folders[0];
    const std::string previous  = directory + "/" + folders[1];

    on_root<OutputError>(comm, [&]() {
      fs::remove_all(temporary);
      fs::create_directories(temporary);
    });

    auto *tria = dynamic_cast<parallel::distributed::Triangulation<dim> *>(
      &sim.grid.get_triangulation());
    Assert(tria != nullptr, ExcInternalError());
    sim.points.handler.prepare_for_serialization();
    const auto &fields = state.cell_fields;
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
      archive << sim.points.handler;
    }
    State with_archive                = state;
    with_archive.strings["particles"] = archive_text.str();
    const std::string text            = serialize(with_archive);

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
  void
  Checkpoint<dim>::write(Simulator<dim> &sim)
  {
    write_state(collect(sim), sim);
    // A resumed run builds a new AMG hierarchy at its first solve; this run
    // does the same, so the two continue identically.
    if (sim.impm)
      {
        auto &pp = sim.impm->pressure_problem;
        pp.preconditioner.reset();
        pp.previous_global_index.clear();
        pp.rebuild_next           = false;
        pp.iterations_after_setup = 0;
      }
  }

  template <int dim>
  void
  Checkpoint<dim>::snapshot(const Simulator<dim> &sim)
  {
    snapshot_state = collect(sim);
    snapshot_cells.clear();
    snapshot_ids.clear();
    snapshot_data.clear();
    const auto &handler = sim.points.handler;
    snapshot_data.reserve(handler.n_locally_owned_particles() *
                          (2 * dim + ParticleProperties<dim>::n_properties));
    for (const auto &cell :
         sim.grid.get_triangulation().active_cell_iterators())
      if (cell->is_locally_owned() && handler.n_particles_in_cell(cell) > 0)
        for (const auto &particle : handler.particles_in_cell(cell))
          {
            snapshot_cells.push_back(cell->active_cell_index());
            snapshot_ids.push_back(particle.get_id());
            const Point<dim> x = particle.get_location();
            const Point<dim> r = particle.get_reference_location();
            for (unsigned int d = 0; d < dim; ++d)
              snapshot_data.push_back(x[d]);
            for (unsigned int d = 0; d < dim; ++d)
              snapshot_data.push_back(r[d]);
            const auto props = particle.get_properties();
            snapshot_data.insert(snapshot_data.end(),
                                 props.begin(),
                                 props.end());
          }
    have_snapshot = true;
  }

  template <int dim>
  bool
  Checkpoint<dim>::write_failure(Simulator<dim> &sim)
  {
    if (!have_snapshot)
      return false;
    // The points as they were at the start of the step, in the same cells
    // and order (the grid does not change within a step).
    auto &handler = sim.points.handler;
    std::vector<typename Triangulation<dim>::active_cell_iterator> by_index(
      sim.grid.get_triangulation().n_active_cells());
    for (const auto &cell :
         sim.grid.get_triangulation().active_cell_iterators())
      by_index[cell->active_cell_index()] = cell;
    handler.clear_particles();
    constexpr unsigned int n_props = ParticleProperties<dim>::n_properties;
    const double          *data    = snapshot_data.data();
    for (unsigned int i = 0; i < snapshot_ids.size(); ++i)
      {
        Point<dim> x, r;
        for (unsigned int d = 0; d < dim; ++d)
          x[d] = *data++;
        for (unsigned int d = 0; d < dim; ++d)
          r[d] = *data++;
        handler.insert_particle(x,
                                r,
                                snapshot_ids[i],
                                by_index[snapshot_cells[i]],
                                ArrayView<const double>(data, n_props));
        data += n_props;
      }
    handler.update_cached_numbers();
    try
      {
        write_state(snapshot_state, sim);
      }
    catch (const OutputError &e)
      {
        if (Utilities::MPI::this_mpi_process(sim.communicator) == 0)
          sim.progress_stream << "impm: the checkpoint of the failed step "
                                 "could not be written: "
                              << e.what() << std::endl;
        return false;
      }
    return true;
  }

  template <int dim>
  void
  Checkpoint<dim>::load(Simulator<dim> &sim)
  {
    const MPI_Comm    comm      = sim.communicator;
    const std::string directory = sim.output_directory;
    std::string       folder, text;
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
    resumed_from  = folder;
    const State s = deserialize(text, folder + "/state.txt");

    // The run must be the one that wrote it.
    const auto numbers = [&](const std::string &name) {
      const auto it = s.numbers.find(name);
      return it == s.numbers.end() ? std::vector<double>() : it->second;
    };
    const auto dimension = numbers("dimension");
    const auto method    = numbers("method");
    if (dimension.size() != 1 || method.size() != 1 || dimension[0] != dim ||
        method[0] != static_cast<int>(sim.method))
      throw InputError(
        "the checkpoint " + folder + " was written by a run with Dimension = " +
        (dimension.size() == 1 ? std::to_string(int(dimension[0])) : "?") +
        " and Method = " +
        (method.size() == 1 ? method_name(int(method[0])) : "?") +
        "; this run has Dimension = " + std::to_string(dim) +
        " and Method = " + method_name(static_cast<int>(sim.method)) +
        ". Checkpoint/Resume = true needs the Dimension and Method of the "
        "checkpoint.");
    std::vector<double> lower, upper, cells;
    for (unsigned int d = 0; d < dim; ++d)
      {
        lower.push_back(sim.grid.lower_corner[d]);
        upper.push_back(sim.grid.upper_corner[d]);
        cells.push_back(sim.grid.n_cells_per_direction[d]);
      }
    if (numbers("lower_corner") != lower || numbers("upper_corner") != upper ||
        numbers("cells_per_axis") != cells)
      throw InputError("the checkpoint " + folder +
                       " was written on another grid: Checkpoint/Resume = "
                       "true needs the Grid/Lower corner, Upper corner and "
                       "Cell size of the checkpoint.");
    if (numbers("n_properties") !=
        std::vector<double>{double(ParticleProperties<dim>::n_properties)})
      throw InputError("the checkpoint " + folder +
                       " stores another set of particle properties (written "
                       "by another version of impm).");

    // The forest on the coarse box, the points and cell fields with it.
    sim.grid.create_triangulation(/*refine=*/false);
    sim.points.initialize(sim.grid);
    auto *tria = dynamic_cast<parallel::distributed::Triangulation<dim> *>(
      &sim.grid.get_triangulation());
    Assert(tria != nullptr, ExcInternalError());
    tria->load(folder + "/triangulation");
    {
      const auto it = s.strings.find("particles");
      if (it == s.strings.end())
        throw InputError("the checkpoint " + folder +
                         " lacks the entry <particles>.");
      std::istringstream            in(it->second);
      boost::archive::text_iarchive archive(in);
      archive >> sim.points.handler;
    }
    sim.points.handler.deserialize();
    sim.points.handler.update_cached_numbers();

    State              with_fields   = s;
    const auto         n_fields      = numbers("n_cell_fields");
    const unsigned int n_cell_fields = n_fields.empty() ? 0 : n_fields[0];
    with_fields.cell_fields.assign(n_cell_fields,
                                   std::vector<double>(tria->n_active_cells(),
                                                       0.));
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
        auto &fields = with_fields.cell_fields;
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
        sim.cells.update(*tria);
        for (auto &field : fields)
          sim.cells.exchange_to_ghosts(field);
      }
    sim.grid.setup_dofs();
    apply(with_fields, sim);
    loaded = std::move(with_fields);
  }

  template <int dim>
  void
  Checkpoint<dim>::finish_load(Simulator<dim> &sim)
  {
    const State &s      = loaded;
    const auto   number = [&](const std::string &name) {
      const auto it = s.numbers.find(name);
      return it == s.numbers.end() || it->second.empty() ? 0. : it->second[0];
    };
    sim.start_wall_time -= number("wall_time");

    // The postprocessors first: a mismatch of the list names the
    // postprocessor, before the statistics columns would differ.
    SavedState saved(resumed_from);
    saved.numbers = s.numbers;
    saved.strings = s.strings;
    sim.postprocessors.load(saved);
    sim.statistics->load(saved);
    if (sim.writer)
      sim.writer->load(saved);
  }

  template class Checkpoint<1>;
  template class Checkpoint<2>;
  template class Checkpoint<3>;
} // namespace impm
