#pragma once

#include <deal.II/base/tensor.h>

#include <deal.II/lac/la_parallel_vector.h>

#include <impm/background_grid.h>
#include <impm/linear_elastic.h>
#include <impm/material_points.h>

namespace impm
{
  using namespace dealii;

  /**
   * The explicit MPM step of seed 2 section 2 (and seed 1 section 2) in the
   * update-stress-last scheme (USL):
   *
   * 1. P2G: lumped nodal mass m_I (eq. 6), momentum, internal force (eq. 7)
   *    and external (gravity) force (eq. 8), condensed onto the master nodes
   *    of hanging nodes;
   * 2. grid update: v^{n+1/2} = v^{n-1/2} + dt f / m (eq. 10) at nodes with
   *    mass; nodes with zero mass are skipped; velocity conditions and hanging
   *    node values from the constraints;
   * 3. G2P: particle velocity by the FLIP increment, position by the new grid
   *    velocity (eq. 9), and USL: strain rate from the new grid velocity,
   *    stress by the rate form (eq. 27-28), volume by the volumetric strain.
   *
   * The nodal fields live in the FE_Q(1)^dim DoFHandler of the grid; the
   * mass is stored once per component so that all fields share one layout.
   */
  template <int dim>
  class ExplicitMPM
  {
  public:
    using Vector = LinearAlgebra::distributed::Vector<double>;

    ExplicitMPM(const BackgroundGrid<dim> &grid,
                MaterialPoints<dim> &      points,
                const LinearElastic<dim> & material,
                const Tensor<1, dim> &     gravity);

    /// Sizes the nodal vectors after the grid's dofs were (re)distributed.
    void
    reinit_nodal_fields();

    void
    particle_to_grid();

    /// Throws RunFailure when a nodal velocity is not finite.
    void
    update_grid(const double dt, const double time);

    void
    grid_to_particles(const double dt);

    /// One full USL step: P2G, grid update, G2P and stress, sort.
    void
    step(const double dt, const double time);

    Vector mass;
    Vector momentum;
    Vector force;
    Vector velocity_old;
    Vector velocity_new;

  private:
    const BackgroundGrid<dim> &grid;
    MaterialPoints<dim> &      points;
    const LinearElastic<dim> & material;
    const Tensor<1, dim>       gravity;
  };
} // namespace impm
