#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/core/phase_timer.h>
#include <impm/core/simulator.h>
#include <impm/core/stop_signal.h>
#include <impm/materials/linear_elastic.h>
#include <impm/materials/newtonian_fluid.h>
#include <impm/methods/explicit/multi_velocity_contact.h>

#include <unistd.h>

namespace impm
{
  template <int dim>
  void
  Simulator<dim>::declare_parameters(ParameterHandler &prm)
  {
    RunParameters<dim>::declare_parameters(prm);
    BodyForce<dim>::declare_parameters(prm);
    BackgroundGrid<dim>::declare_parameters(prm);
    AdaptiveRefinement<dim>::declare_parameters(prm);
    declare_material_parameters<dim>(prm);
    Bodies<dim>::declare_parameters(prm);
    Methods::declare_parameters<dim>(prm);
    MaterialPoints<dim>::declare_parameters(prm);
    CriticalTimeStep<dim>::declare_parameters(prm);
    Postprocessors<dim>::declare_parameters(prm);
    StabilityAnalysis<dim>::declare_parameters(prm);
    Checkpoint<dim>::declare_parameters(prm);
  }

  template <int dim>
  Simulator<dim>::Simulator(ParameterHandler  &prm,
                            const std::string &input_directory,
                            MPI_Comm           communicator,
                            std::ostream      &progress_stream)
      : communicator(communicator)
      , progress_stream(progress_stream)
      , grid(communicator)
      , timer_stream(progress_stream,
                     Utilities::MPI::this_mpi_process(communicator) == 0)
      // Each rank times its own phases (the summary's statistics over the
      // ranks are collective, print_summary): a TimerOutput on the whole
      // communicator synchronises every section and, destroyed while an
      // error unwinds, prints a banner before impm's message.
      , timer(MPI_COMM_SELF,
              timer_stream,
              TimerOutput::never,
              TimerOutput::wall_times)
  {
    parameters.parse_parameters(prm);
    body_force.parse_parameters(prm);
    check_method_and_model(prm);
    grid.parse_parameters(prm);
    adaptive.parse_parameters(prm);
    grid.build_obstacle(adaptive.enabled && adaptive.refines_obstacle ?
                          adaptive.maximum_level :
                          0);
    bodies.parse_parameters(prm);
    points.parse_parameters(prm, input_directory);
    points.with_deformation_gradient = bodies.needs_deformation_gradient();
    // The inflow's sites at the regular seeding's spacing of Cell size.
    grid.inflow.build_sites(grid.boundary_types,
                            grid.lower_corner,
                            grid.upper_corner,
                            grid.cell_size / points.particles_per_cell);
    time_stepping.parse_parameters(prm);
    postprocessors.parse_parameters(prm);
    checkpoint.parse_parameters(prm);
    check_parameter_combinations(prm);
    if (parameters.mode == Mode::stability_analysis)
      {
        stability_analysis.parse_parameters(prm);
        return;
      }
    time_control.emplace(parameters.end_time, postprocessors.output_interval);
    method = Methods::create<dim>(parameters.method,
                                  prm,
                                  {grid,
                                   points,
                                   bodies,
                                   cells,
                                   level_set,
                                   gimp,
                                   time_stepping,
                                   adaptive,
                                   body_force.value(),
                                   timer});
    for (std::vector<double> *field : method->transferred_cell_fields())
      adaptive.transferred_fields.push_back(field);
  }

  template <int dim>
  void
  Simulator<dim>::run()
  {
    start_wall_time = wall_clock();
    if (parameters.mode == Mode::stability_analysis)
      {
        grid.create_triangulation();
        grid.setup_dofs();
        stability_analysis.run(grid,
                               bodies,
                               parameters.output_directory,
                               progress_stream);
        return;
      }
    if (!is_set_up)
      setup();
    const bool root = Utilities::MPI::this_mpi_process(communicator) == 0;
    const bool live =
      root && &progress_stream == &std::cout && isatty(STDOUT_FILENO);
    TimeControl &time = *time_control;

    if (root)
      progress_stream << "impm: " << dim << "D " << method->description()
                      << ", " << points.handler.n_global_particles()
                      << " material points, "
                      << grid.n_box_cells
                      << " cells, "
                      << Utilities::MPI::n_mpi_processes(communicator)
                      << " MPI rank(s), to t = " << parameters.end_time
                      << " s; output in " << parameters.output_directory
                      << std::endl;
    if (!checkpoint.resumed_from.empty())
      {
        // The rows and frames up to the checkpoint are there already.
        if (root)
          progress_stream << "impm: resuming from " << checkpoint.resumed_from
                          << " at step " << time.step << ", t = " << time.time
                          << " s" << std::endl;
      }
    else
      {
        write_output();
        time.start_output_schedule();
      }
    // A resumed run counts the wall time of the steps before it.
    loop_start = wall_clock() - stepping_wall_time;
    time.start_progress();

    while (!time.finished())
      {
        take_step();
        if (time.step % adaptive.interval == 0)
          adapt_grid(/*initial=*/false);
        const bool output_due = time.output_due();
        if (output_due)
          {
            write_output();
            time.schedule_next_output();
          }
        const bool checkpoint_due =
          checkpoint.interval > 0 && time.step % checkpoint.interval == 0;
        if (checkpoint_due)
          {
            write_checkpoint();
            partition_as_after_checkpoint();
          }
        if (root)
          time.print_progress(progress_stream,
                              live,
                              wall_clock() - loop_start,
                              method->solver_iterations(),
                              points.handler.n_global_particles(),
                              grid.n_box_cells);
        if (StopSignal::requested(communicator))
          {
            if (live)
              progress_stream << '\n';
            stop_on_signal(output_due, checkpoint_due);
          }
      }
    stepping_wall_time = wall_clock() - loop_start;
    if (live)
      progress_stream << '\n';
    print_summary();
  }

  template <int dim>
  void
  Simulator<dim>::take_step()
  {
    TimeControl &time = *time_control;
    if (checkpoint.interval > 0) // what a failed step falls back to
      {
        stepping_wall_time = wall_clock() - loop_start;
        failure_snapshot   = collect_checkpoint();
        points.backup(grid);
      }
    // The method chooses the step once its first P2G collected what the
    // formula needs.
    const auto choose_time_step = [&]() {
      const double formula_start = wall_clock();
      const double size          = method->stable_time_step();
      time_step_wall_time += wall_clock() - formula_start;
      const double dt = time.choose_time_step(size);
      method->set_output_after_step(time.step_ends_in_output());
      return dt;
    };
    try
      {
        body_force.update(time.time); // b(t^n) for the whole step
        if (grid.inflow.exists()) // the inflow's nodal velocity at t^n
          grid.set_inflow_time(time.time);
        time.set_taken_time_step(method->step(choose_time_step, time.time));
        if (grid.inflow.exists())
          points.inject(grid,
                        cells,
                        time.time,
                        time.dt,
                        bodies[0].reference_density());
      }
    catch (const RunFailure &)
      {
        keep_failed_state();
        throw;
      }
    time.advance();
    particle_steps += points.handler.n_global_particles();
  }

  template <int dim>
  void
  Simulator<dim>::check_method_and_model(ParameterHandler &prm) const
  {
    const std::string  name  = method_name(parameters.method);
    const unsigned int n_set = Bodies<dim>::n_bodies_set(prm);
    if (n_set > 0)
      {
        const std::string bodies =
          "Bodies/Number of bodies = " + std::to_string(n_set);
        if (parameters.mode == Mode::stability_analysis && n_set > 1)
          throw InputError(bodies + " is not allowed with Mode = stability "
                           "analysis, which takes one body.");
        // The one body's parameters would be silently unused.
        const std::vector<std::array<std::string, 3>> top_level = {
          {{"Material", "Model", "linear elastic"}},
          {{"Material points", "Particle file", ""}},
          {{"Material points/Region", "Function expression", "1"}}};
        for (const auto &[section, entry, fallback] : top_level)
          {
            const std::string value =
              prm.get(Utilities::split_string_list(section, '/'), entry);
            if (value != fallback)
              throw InputError(section + "/" + entry + " = " + value +
                               " is not used with " + bodies +
                               ": each body's material and region are in "
                               "Bodies/Body 0 ... Body " +
                               std::to_string(n_set - 1) +
                               " (doc/parameters.md); set it there.");
          }
      }
    for (unsigned int k = 0; k < std::max(n_set, 1u); ++k)
      {
        auto path = Bodies<dim>::subsection_path(n_set, k);
        path.push_back("Material");
        const std::string model = prm.get(path, "Model");
        const std::string entry =
          Bodies<dim>::parameter_prefix(n_set, k) + "Material/Model";
        // The fluid methods' fluid is body 0; WCMPM's further bodies are
        // solids in it (doc/solids_and_fsi.md).
        const bool fluid_body = parameters.fluid() && k == 0;
        if (fluid_body != (model == "Newtonian fluid"))
          throw InputError(
            entry + " = " + model + " does not go with Method = " + name +
            (k == 0 ?
               ": Method = explicit takes Model = linear elastic, "
               "neo-Hookean or St. Venant-Kirchhoff, Method = iMPM and WCMPM "
               "take Model = Newtonian fluid." :
               ": the bodies after body 0 are solids (Model = linear "
               "elastic, neo-Hookean or St. Venant-Kirchhoff)."));
        if (parameters.mode == Mode::stability_analysis &&
            !parameters.fluid() && model != "linear elastic")
          throw InputError("Mode = stability analysis needs " + entry +
                           " = linear elastic (seed 2's eigenvalue problem "
                           "is linear), not " +
                           model + ".");
      }
    if (parameters.fluid() && dim == 1)
      throw InputError("Method = " + name + " needs Dimension = 2 or 3, not 1.");
    if (parameters.fluid() && parameters.mode == Mode::stability_analysis)
      throw InputError("Mode = stability analysis needs Method = explicit, "
                       "not " +
                       name + ".");
  }

  template <int dim>
  void
  Simulator<dim>::check_parameter_combinations(ParameterHandler &prm) const
  {
    const std::string name      = method_name(parameters.method);
    const bool        stability = parameters.mode == Mode::stability_analysis;
    const bool moving_mesh =
      time_stepping.scheme == StressUpdateScheme::moving_mesh;
    // Each output interval is a statistics row (and a frame): a schedule
    // beyond what a run can write, or below the time's resolution, would
    // not end.
    if (!stability &&
        parameters.end_time / postprocessors.output_interval >
          TimeControl::max_steps)
      throw InputError(
        "Postprocess/Output interval = " +
        number_text(postprocessors.output_interval) +
        " is not allowed with End time = " + number_text(parameters.end_time) +
        ": it asks for " +
        number_text(parameters.end_time / postprocessors.output_interval) +
        " outputs; it must be at least End time / " +
        number_text(TimeControl::max_steps) + ".");
    if ((checkpoint.interval > 0 || checkpoint.resume) && moving_mesh &&
        !stability)
      throw InputError(
        "Checkpoint/" +
        std::string(checkpoint.resume ?
                      "Resume = true" :
                      "Interval = " + std::to_string(checkpoint.interval)) +
        " is not available with Time stepping/Scheme = moving mesh (the "
        "moved grid is not checkpointed): use Interval = 0 and Resume = "
        "false, or Scheme = USL, USF or MUSL.");
    if (points.gimp)
      {
        // Seed 2's eigenvalue problem and the moving mesh are built on the
        // cell's Q1 functions.
        if (stability || moving_mesh)
          throw InputError(
            "Material points/Interpolation = GIMP needs Mode = simulation "
            "and Time stepping/Scheme = USL, USF or MUSL, not " +
            std::string(stability ? "Mode = stability analysis" :
                                    "Scheme = moving mesh") +
            " (both are built on the cell's Q1 functions).");
        if (grid.static_refinement_levels > 0)
          throw InputError("Material points/Interpolation = GIMP needs a "
                           "grid without hanging nodes: Grid/Static "
                           "refinement/Levels must be 0, not " +
                           std::to_string(grid.static_refinement_levels) + ".");
        if (parameters.method != Method::iMPM &&
            time_stepping.fixed_time_step == 0 &&
            time_stepping.formula != CriticalTimeStepFormula::original)
          throw InputError("Material points/Interpolation = GIMP with Method "
                           "= " +
                           name +
                           " takes Time stepping/Critical time step "
                           "formula = original (the one- and two-cell "
                           "formulas are for the standard MPM functions).");
      }
    {
      // Bodies/Contact: what the multi-velocity contact needs, and its
      // friction unused without it.
      prm.enter_subsection("Bodies");
      const std::string friction     = prm.get("Friction coefficient");
      const bool        has_friction = prm.get_double("Friction coefficient") != 0;
      prm.leave_subsection();
      const unsigned int n_set = Bodies<dim>::n_bodies_set(prm);
      std::string        why;
      if (!MultiVelocityContact<dim>::is_enabled(prm))
        {
          if (has_friction)
            throw InputError("Bodies/Friction coefficient = " + friction +
                             " needs Bodies/Contact = multi-velocity (the "
                             "single velocity field has no friction law); "
                             "set Contact = multi-velocity or the "
                             "coefficient to 0.");
        }
      else if (n_set < 2)
        why = "Bodies/Number of bodies >= 2, not " + std::to_string(n_set);
      else if (parameters.method == Method::iMPM)
        why = "Method = explicit or WCMPM, not iMPM (its projection is on "
              "the one velocity field)";
      else if (moving_mesh)
        why = "Time stepping/Scheme = USL, USF or MUSL, not moving mesh";
      if (!why.empty())
        throw InputError("Bodies/Contact = multi-velocity needs " + why + ".");
    }
    if (parameters.method == Method::WCMPM)
      {
        prm.enter_subsection("Material");
        const std::string surface_tension =
          prm.get("Surface tension coefficient");
        prm.leave_subsection();
        if (dynamic_cast<const NewtonianFluid<dim> &>(bodies[0])
              .surface_tension > 0)
          throw InputError(
            "Material/Surface tension coefficient = " + surface_tension +
            " needs Method = iMPM (the ghost-fluid surface pressure); WCMPM "
            "takes 0.");
      }
    // F is on the points of finite-strain bodies only.
    const auto &fields = postprocessors.output_fields;
    if (std::find(fields.begin(), fields.end(), "deformation_gradient") !=
          fields.end() &&
        !bodies.needs_deformation_gradient())
      {
        prm.enter_subsection("Postprocess");
        const std::string value = prm.get("Output fields");
        prm.leave_subsection();
        throw InputError(
          "Postprocess/Output fields = " + value +
          ": deformation_gradient needs a finite-strain body (Material/Model "
          "= neo-Hookean or St. Venant-Kirchhoff), whose points carry F; "
          "this scene has none.");
      }
    // The damping is the explicit solids' dynamic relaxation: in a fluid
    // method it would damp the fluid, and seed 2's eigenvalue problem is
    // undamped.
    if (time_stepping.mass_damping > 0 && (parameters.fluid() || stability))
      {
        prm.enter_subsection("Time stepping");
        const std::string value = prm.get("Mass damping");
        prm.leave_subsection();
        throw InputError("Time stepping/Mass damping = " + value +
                         " needs Method = explicit and Mode = simulation, "
                         "not " +
                         (stability ? std::string("Mode = stability analysis")
                                    : "Method = " + name) +
                         "; 0 turns it off.");
      }
    if (adaptive.enabled)
      {
        std::string why;
        if (dim == 1)
          why = "Dimension = 1 (a serial grid; use Static refinement)";
        else if (points.gimp)
          why = "Material points/Interpolation = GIMP (its node lattice "
                "needs a grid without hanging nodes)";
        else if (moving_mesh)
          why = "Time stepping/Scheme = moving mesh (the grid moves with "
                "the points)";
        else if (stability)
          why = "Mode = stability analysis";
        else if (adaptive.criterion ==
                   AdaptiveRefinement<dim>::Criterion::free_surface &&
                 !parameters.fluid())
          why = "Method = explicit (no free surface: use Criterion = "
                "material)";
        if (!why.empty())
          throw InputError(
            "Grid/Adaptive refinement/Enabled = true does not go with " + why +
            ".");
      }
  }

  template class Simulator<1>;
  template class Simulator<2>;
  template class Simulator<3>;
} // namespace impm
