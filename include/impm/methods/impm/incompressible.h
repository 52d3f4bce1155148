#pragma once

#include <impm/materials/newtonian_fluid.h>
#include <impm/methods/impm/incompressible_mpm.h>
#include <impm/methods/interface.h>

#include <array>

namespace impm
{
  namespace Methods
  {
    /**
     * `Method = iMPM`: the incompressible MPM of seed 1 sections 3-6
     * (IncompressibleMPM: the step, the pressure Poisson problem, the free
     * surface), with its own time step (advective, viscous and capillary
     * limits) and the run summary of the pressure solves.
     */
    template <int dim>
    class Incompressible : public Interface<dim>
    {
    public:
      /// Reads subsection Incompressible; InputError where the free surface
      /// does not go with the grid.
      Incompressible(const Scene<dim> &scene, ParameterHandler &prm);

      /// "iMPM", with the viscous step of a viscous fluid.
      std::string
      description() const override;

      void
      update_cell_fields() override;
      void
      initialize_state() override;
      void
      set_output_after_step(const bool output) override
      {
        impm.report_pressure = output;
      }

      void
      update_free_surface() override;

      /// The advected surface keeps its values: its ghosts and cell types.
      void
      after_grid_change() override;

      /// The pressure (the next solve's initial guess) and the advected
      /// surface.
      std::vector<std::vector<double> *>
      transferred_cell_fields() override;

      double
      stable_time_step() override;

      double
      step(const std::function<double()> &choose_time_step,
           const double                   time) override;

      void
      fill_state(SimulationState<dim> &state) const override;

      std::string
      solver_iterations() const override
      {
        return std::to_string(impm.pressure_problem.last_iterations);
      }

      /// The pressure solves, the time step limits, the divergence ratio.
      void
      print_summary(std::ostream            &out,
                    const unsigned long long n_steps,
                    const double             stepping_wall_time) const override;

      void
      save(SavedState &state) const override;
      void
      load(const SavedState &state) override;

      /// The pressure, phi and the cell types.
      std::vector<std::vector<double>>
      save_cell_fields() const override;
      void
      load_cell_fields(const std::vector<std::vector<double>> &fields) override;

      /// A resumed run builds a new AMG hierarchy at its first solve, and
      /// starts its first implicit viscous solve from zero with the
      /// pressure's velocity from the cell pressure.
      void
      after_checkpoint() override
      {
        impm.pressure_problem.reset_preconditioner();
        impm.implicit_viscosity.reset_start();
        impm.reset_pressure_velocity();
      }

      /// The step's stages, for the unit tests.
      IncompressibleMPM<dim> &
      get_incompressible_mpm()
      {
        return impm;
      }

    private:
      IncompressibleMPM<dim> impm;
      /// Steps limited by each TimeStepLimit.
      std::array<unsigned long long,
                 static_cast<unsigned int>(TimeStepLimit::n_limits)>
        limit_counts{};
    };
  } // namespace Methods
} // namespace impm
