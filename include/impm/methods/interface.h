#pragma once

#include <deal.II/base/parameter_handler.h>
#include <deal.II/base/tensor.h>
#include <deal.II/base/timer.h>

#include <impm/checkpoint/saved_state.h>
#include <impm/core/parameters.h>
#include <impm/critical_time_step/critical_time_step.h>
#include <impm/free_surface/level_set.h>
#include <impm/grid/adaptive_refinement.h>
#include <impm/grid/background_grid.h>
#include <impm/grid/cell_table.h>
#include <impm/materials/bodies.h>
#include <impm/methods/explicit/explicit_mpm.h>
#include <impm/particles/gimp.h>
#include <impm/particles/material_points.h>
#include <impm/postprocess/interface.h>

#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * The solution methods (`Method`): one class each, behind one interface,
   * so that the time loop of Simulator::run() names verbs and never asks
   * which method runs (doc/architecture.md).
   */
  namespace Methods
  {
    /**
     * What every method works on: one grid, the points of the body and its
     * material model, the cell fields on the grid and the time stepping
     * parameters. Owned by the Simulator; a method keeps references.
     */
    template <int dim>
    struct Scene
    {
      BackgroundGrid<dim>            &grid;
      MaterialPoints<dim>            &points;
      const Bodies<dim>              &bodies;
      CellTable<dim>                 &cells;
      LevelSet<dim>                  &level_set;
      GIMPInterpolation<dim>         &gimp;
      const CriticalTimeStep<dim>    &time_stepping;
      const AdaptiveRefinement<dim>  &adaptive;
      const Tensor<1, dim>           &body_force;
      TimerOutput                    &timer;

      /// The cell table after a change of the grid, and with uGIMP the
      /// node lattice built on it.
      void
      update_cell_table() const
      {
        cells.update(grid);
        if (points.gimp)
          gimp.update(cells, grid);
      }
    };

    /**
     * A method's lifecycle: built from the parameters (its constructor
     * checks what it needs of the other modules, InputError), then per step
     * stable_time_step() inside step(); after every change of the grid
     * update_cell_fields(); for checkpoints save()/load() of its scalars by
     * name and of its cell fields by active cell index; for the
     * postprocessors fill_state().
     *
     * Every method transfers with the explicit MPM engine (ExplicitMPM, one
     * per method, the P2G/G2P of seed 2 section 2), whose nodal fields the
     * grid output shows.
     */
    template <int dim>
    class Interface
    {
    public:
      virtual ~Interface() = default;

      /// The method in the run's first line: "iMPM", "WCMPM (USL)",
      /// "explicit MPM (MUSL)".
      virtual std::string
      description() const = 0;

      /// The P2G/G2P engine and its nodal fields.
      ExplicitMPM<dim> &
      transfer()
      {
        return mpm;
      }

      /// Sizes the nodal fields after the grid's dofs were (re)distributed.
      virtual void
      reinit_nodal_fields()
      {
        mpm.reinit_nodal_fields();
      }

      /// The cell fields of the present state (the free surface, the cell
      /// pressure), after the set-up and every change of the grid.
      virtual void
      update_cell_fields()
      {}

      /// The state at t = 0 that is not the points' (iMPM: the pressure of
      /// the scene's forces), after the set-up of a run that does not resume.
      virtual void
      initialize_state()
      {}

      /// Called with the step's size chosen: whether its end will be
      /// written (a statistics row, a frame), so that a method can compute
      /// what only the output reads (iMPM: the pressure of the step's
      /// forces).
      virtual void
      set_output_after_step(const bool)
      {}

      /// The free surface of the points where they are now, for the
      /// refinement criterion `free surface`.
      virtual void
      update_free_surface()
      {}

      /// After the grid was refined or repartitioned, before the points are
      /// split or seeded anew.
      virtual void
      after_grid_change()
      {}

      /// The cell fields that are state (not rebuilt from the points) and
      /// move with their cells when the grid changes.
      virtual std::vector<std::vector<double> *>
      transferred_cell_fields()
      {
        return {};
      }

      /// The step to take from the present state (before the cut to End
      /// time); called by step() through its @p choose_time_step.
      virtual double
      stable_time_step() = 0;

      /// One step from @p time; dt = choose_time_step() once the step knows
      /// what its formula needs. Returns the step taken (iMPM may shorten
      /// it after the pressure solve).
      virtual double
      step(const std::function<double()> &choose_time_step,
           const double                   time) = 0;

      /// Whether the step comes from a critical time step formula of seed 2
      /// (the summary says how much of the run it cost).
      virtual bool
      uses_critical_time_step() const
      {
        return false;
      }

      /// What the postprocessors and the output see of this method.
      virtual void
      fill_state(SimulationState<dim> &state) const
      {
        state.bodies         = &scene.bodies;
        state.nodal_mass     = &mpm.mass;
        state.nodal_velocity = &mpm.velocity_new;
      }

      /// The progress line's `solver it.` field.
      virtual std::string
      solver_iterations() const
      {
        return "-";
      }

      /// Lines of the run summary after the `done` line (rank 0 writes).
      virtual void
      print_summary(std::ostream &, const unsigned long long, const double) const
      {}

      /// The scalars a resumed run needs, by name (doc/checkpoint.md).
      virtual void
      save(SavedState &state) const
      {
        state.set("previous_dt", mpm.previous_dt);
      }
      virtual void
      load(const SavedState &state)
      {
        mpm.previous_dt = state.get("previous_dt");
      }

      /// The cell fields a checkpoint stores, by active cell index.
      virtual std::vector<std::vector<double>>
      save_cell_fields() const
      {
        return {};
      }
      virtual void
      load_cell_fields(const std::vector<std::vector<double>> &)
      {}

      /// After a checkpoint was written: what the resumed run rebuilds, this
      /// run rebuilds too, so that both continue identically.
      virtual void
      after_checkpoint()
      {}

    protected:
      explicit Interface(const Scene<dim> &scene)
          : scene(scene)
          , mpm(scene.grid,
                scene.cells,
                scene.points,
                scene.bodies,
                scene.body_force)
      {
        mpm.timer = &scene.timer;
        if (scene.points.gimp)
          mpm.gimp = &scene.gimp;
      }

      Scene<dim>       scene;
      ExplicitMPM<dim> mpm;
    };

    /// The method `Method` names, with its parameters parsed and checked.
    template <int dim>
    std::unique_ptr<Interface<dim>>
    create(const Method method, ParameterHandler &prm, const Scene<dim> &scene);

    /// Declares the parameters of every method.
    template <int dim>
    void
    declare_parameters(ParameterHandler &prm);
  } // namespace Methods
} // namespace impm
