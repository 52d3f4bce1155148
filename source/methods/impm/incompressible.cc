#include <deal.II/base/mpi.h>

#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/methods/impm/incompressible.h>

#include <cmath>
#include <iomanip>

namespace impm
{
  namespace Methods
  {
    template <int dim>
    Incompressible<dim>::Incompressible(const Scene<dim> &scene,
                                        ParameterHandler &prm)
        : Interface<dim>(scene)
        , impm(scene.grid,
               scene.points,
               this->mpm,
               scene.bodies,
               scene.body_force,
               scene.cells,
               scene.level_set)
    {
      impm.parse_parameters(prm);
      if (scene.time_stepping.fixed_time_step == 0)
        impm.shorten_to_cfl = scene.time_stepping.cfl_number;
      if (impm.advected_surface && scene.grid.static_refinement_levels > 0)
        throw InputError(
          "Incompressible/Free surface = advected level set needs a grid "
          "without hanging nodes (its WENO stencils are uniform): Grid/"
          "Static refinement/Levels must be 0, not " +
          std::to_string(scene.grid.static_refinement_levels) + ".");
      const bool gimp = prm.get(std::vector<std::string>{"Material points"},
                                "Interpolation") == "GIMP";
      impm.implicit_viscosity.automatic &= !gimp; // explicit, as below
      if (impm.implicit_viscosity.enabled && gimp)
        throw InputError(
          "Incompressible/Viscous step = implicit is not allowed with "
          "Material points/Interpolation = GIMP: its operator is built with "
          "the standard shape functions of the points' cells; use "
          "Interpolation = MPM or Viscous step = explicit.");
      if (scene.bodies.size() > 1)
        {
          // What iMPM's solids cannot be combined with (exit 1).
          const auto refuse = [&](const std::string &setting,
                                  const std::string &why) {
            throw InputError(setting +
                             " is not allowed with solid bodies in Method = "
                             "iMPM (Bodies/Number of bodies = " +
                             std::to_string(scene.bodies.size()) + "): " + why);
          };
          // The surface of the solids is the level set's too: the advected
          // one and surface tension would treat it as the water's.
          if (impm.advected_surface)
            refuse("Incompressible/Free surface = advected level set",
                   "the level set is the surface of all the material; use "
                   "Free surface = particles.");
          if (gimp)
            refuse("Material points/Interpolation = GIMP",
                   "the solids' nodal density is built with the standard "
                   "functions; use Interpolation = MPM.");
          const auto &fluid =
            dynamic_cast<const NewtonianFluid<dim> &>(scene.bodies[0]);
          if (fluid.surface_tension > 0)
            refuse("Bodies/Body 0/Material/Surface tension coefficient = " +
                     number_text(fluid.surface_tension),
                   "the level set's surface is that of the solids too; use "
                   "0.");
        }
      if (impm.advected_surface && scene.adaptive.enabled)
        throw InputError(
          "Incompressible/Free surface = advected level set needs a grid "
          "without hanging nodes (its WENO stencils are uniform): Grid/"
          "Adaptive refinement/Enabled must be false.");
    }

    template <int dim>
    void
    Incompressible<dim>::update_free_surface()
    {
      impm.update_free_surface();
    }

    template <int dim>
    void
    Incompressible<dim>::update_cell_fields()
    {
      auto &cells = this->scene.cells;
      this->scene.update_cell_table();
      // The advected surface must not be rebuilt from the points.
      impm.update_free_surface();
      if (impm.pressure_problem.pressure.size() != cells.n_cells())
        impm.pressure_problem.pressure.assign(cells.n_cells(), 0.);
    }

    template <int dim>
    void
    Incompressible<dim>::initialize_state()
    {
      const auto &time_stepping = this->scene.time_stepping;
      impm.initialize_pressure([&]() {
        TimeStepLimit limit;
        return time_stepping.fixed_time_step > 0
                 ? time_stepping.fixed_time_step
                 : impm.stable_time_step(time_stepping.cfl_number,
                                         time_stepping.maximum_time_step,
                                         /*viscous_limit=*/false,
                                         limit);
      });
    }

    template <int dim>
    std::string
    Incompressible<dim>::description() const
    {
      if (!impm.viscous())
        return "iMPM";
      return impm.implicit_viscosity.enabled ? "iMPM, implicit viscous step"
                                             : "iMPM, explicit viscous step";
    }

    template <int dim>
    void
    Incompressible<dim>::after_grid_change()
    {
      if (!impm.advected_surface)
        return;
      auto &cells     = this->scene.cells;
      auto &level_set = this->scene.level_set;
      cells.update(this->scene.grid);
      cells.exchange_to_ghosts(level_set.phi);
      level_set.type.resize(cells.n_cells());
      for (unsigned int c = 0; c < cells.n_cells(); ++c)
        level_set.type[c] =
          level_set.phi[c] < 0 ? CellType::fluid : CellType::air;
    }

    template <int dim>
    std::vector<std::vector<double> *>
    Incompressible<dim>::transferred_cell_fields()
    {
      std::vector<std::vector<double> *> fields = {
        &impm.pressure_problem.pressure};
      // The advected surface is state, not rebuilt from the points: it
      // moves with its cells when the ranks are repartitioned.
      if (impm.advected_surface)
        fields.push_back(&this->scene.level_set.phi);
      return fields;
    }

    template <int dim>
    double
    Incompressible<dim>::stable_time_step()
    {
      const auto   &time_stepping = this->scene.time_stepping;
      TimeStepLimit limit         = TimeStepLimit::fixed;
      const double  dt =
        time_stepping.fixed_time_step > 0
           ? time_stepping.fixed_time_step
           : impm.stable_time_step(time_stepping.cfl_number,
                                  time_stepping.maximum_time_step,
                                  !impm.implicit_viscosity.enabled,
                                  limit);
      ++limit_counts[static_cast<unsigned int>(limit)];
      return dt;
    }

    template <int dim>
    double
    Incompressible<dim>::step(const std::function<double()> &choose_time_step,
                              const double                   time)
    {
      if (this->scene.points.gimp) // the node lattice, if the grid changed
        this->scene.update_cell_table();
      return impm.step(choose_time_step, time);
    }

    template <int dim>
    void
    Incompressible<dim>::fill_state(SimulationState<dim> &state) const
    {
      Interface<dim>::fill_state(state);
      state.cells               = &this->scene.cells;
      state.level_set           = &this->scene.level_set;
      state.pressure            = &impm.reported_pressure();
      state.pressure_iterations = impm.pressure_problem.last_iterations;
      state.divergence_ratio    = impm.last_divergence_ratio;
    }

    template <int dim>
    void
    Incompressible<dim>::print_summary(std::ostream            &out,
                                       const unsigned long long n_steps,
                                       const double stepping_wall_time) const
    {
      const MPI_Comm communicator = this->scene.grid.communicator;
      const auto    &pp           = impm.pressure_problem;
      const double   assembly = Utilities::MPI::max(pp.assembly_time, communicator);
      const double   setup    = Utilities::MPI::max(pp.setup_time, communicator);
      const double   cg       = Utilities::MPI::max(pp.cg_time, communicator);
      const double   level_set_wall =
        Utilities::MPI::max(impm.level_set_time, communicator);
      const auto  &viscous = impm.implicit_viscosity;
      const double viscous_time =
        Utilities::MPI::max(viscous.solve_time, communicator);
      const double viscous_assembly =
        Utilities::MPI::max(viscous.assembly_time, communicator);
      if (Utilities::MPI::this_mpi_process(communicator) != 0)
        return;
      const double per_cell = 1e6 / std::max<double>(pp.total_fluid_cells, 1);
      out << "impm: pressure solve: " << pp.n_solves << " solves of "
          << std::setprecision(3)
          << pp.total_fluid_cells / std::max(pp.n_solves, 1u)
          << " fluid cells on average, "
          << static_cast<double>(pp.total_iterations) /
               std::max(pp.n_solves, 1u)
          << " CG iterations on average ("
          << static_cast<double>(pp.residual_iterations) /
               std::max(pp.n_residual_solves, 1u)
          << " more for the divergence kept from the last step), "
          << (assembly + setup + cg) * per_cell
          << " us per fluid cell (assembly " << assembly * per_cell
          << ", preconditioner " << setup * per_cell << ", CG " << cg * per_cell
          << "), matrix of the fluid cells and " << pp.superset_layers
          << " layers around them built " << pp.n_supersets
          << " times, preconditioner set up " << pp.n_setups
          << " times and recomputed on kept aggregates " << pp.n_recomputes
          << " times; level set "
          << level_set_wall * per_cell << " us per fluid cell ("
          << static_cast<double>(impm.level_set.n_distance_updates) /
               std::max(impm.level_set.n_computes, 1ull)
          << " distance and "
          << static_cast<double>(impm.level_set.n_depth_updates) /
               std::max(impm.level_set.n_computes, 1ull)
          << " depth cell updates per call); "
          << std::setprecision(2)
          << 100 * (assembly + setup + cg) /
               std::max(stepping_wall_time, 1e-300)
          << "% of the run in the pressure solve. Time step limited by";
      if (impm.n_shortened_steps > 0)
        out << " (" << impm.n_shortened_steps
            << " shortened after the pressure solve, where "
               "points would cross more than a cell)";
      const unsigned long long steps = std::max<unsigned long long>(n_steps, 1);
      bool                     first = true;
      for (unsigned int l = 0; l < limit_counts.size(); ++l)
        if (limit_counts[l] > 0)
          {
            out << (first ? " " : ", ")
                << time_step_limit_name(static_cast<TimeStepLimit>(l)) << " in "
                << std::setprecision(3) << 100. * limit_counts[l] / steps
                << "%";
            first = false;
          }
      out << " of the steps";
      if (limit_counts[static_cast<unsigned int>(TimeStepLimit::viscosity)] >
          0)
        out << " (Incompressible/Viscous step = implicit lifts the viscous "
               "limit)";
      out << ". Interior divergence after the "
             "correction / before: mean "
          << std::setprecision(3)
          << impm.divergence_ratio_sum / std::max(impm.n_divergence_ratios, 1u)
          << ", largest " << impm.divergence_ratio_max << "." << std::endl;
      if (viscous.n_solves > 0)
        out << "impm: implicit viscous step: " << viscous.n_solves
            << " solves, " << std::setprecision(3)
            << static_cast<double>(viscous.total_iterations) /
                 viscous.n_solves
            << " CG iterations on average, sparsity built "
            << viscous.n_patterns << " times, " << viscous_time
            << " s in all (assembly " << viscous_assembly << " s)."
            << std::endl;
    }

    template <int dim>
    void
    Incompressible<dim>::save(SavedState &state) const
    {
      Interface<dim>::save(state);
      impm.save(state);
      std::vector<double> counts;
      for (const auto c : limit_counts)
        counts.push_back(double(c));
      state.set("limit_counts", counts);
    }

    template <int dim>
    void
    Incompressible<dim>::load(const SavedState &state)
    {
      Interface<dim>::load(state);
      impm.load(state);
      const auto &counts = state.get_vector("limit_counts");
      for (unsigned int i = 0; i < limit_counts.size() && i < counts.size();
           ++i)
        {
          // A count, as SavedState::get_count() checks one.
          if (!(counts[i] >= 0) || counts[i] != std::floor(counts[i]) ||
              !(counts[i] <= 9007199254740992.))
            throw InputError("the checkpoint " + state.source() +
                             ": entry <limit_counts> holds " +
                             Utilities::to_string(counts[i]) +
                             ", not a count.");
          limit_counts[i] = static_cast<unsigned long long>(counts[i]);
        }
    }

    template <int dim>
    std::vector<std::vector<double>>
    Incompressible<dim>::save_cell_fields() const
    {
      // The pressure is the next solve's initial guess, phi and the cell
      // types the advected surface.
      const unsigned int n_cells =
        this->scene.grid.get_triangulation().n_active_cells();
      const auto &p         = impm.pressure_problem.pressure;
      const auto &level_set = this->scene.level_set;
      std::vector<std::vector<double>> fields(3,
                                              std::vector<double>(n_cells, 0.));
      for (unsigned int c = 0; c < n_cells && c < p.size(); ++c)
        fields[0][c] = p[c];
      for (unsigned int c = 0; c < n_cells && c < level_set.phi.size(); ++c)
        fields[1][c] = level_set.phi[c];
      for (unsigned int c = 0; c < n_cells && c < level_set.type.size(); ++c)
        fields[2][c] = static_cast<double>(level_set.type[c]);
      return fields;
    }

    template <int dim>
    void
    Incompressible<dim>::load_cell_fields(
      const std::vector<std::vector<double>> &fields)
    {
      AssertDimension(fields.size(), 3);
      const unsigned int n_cells =
        this->scene.grid.get_triangulation().n_active_cells();
      auto &level_set                = this->scene.level_set;
      impm.pressure_problem.pressure = fields[0];
      level_set.phi                  = fields[1];
      level_set.type.resize(n_cells);
      for (unsigned int c = 0; c < n_cells; ++c)
        level_set.type[c] =
          fields[2][c] > 0.5 ? CellType::fluid : CellType::air;
    }

    template class Incompressible<1>;
    template class Incompressible<2>;
    template class Incompressible<3>;
  } // namespace Methods
} // namespace impm
