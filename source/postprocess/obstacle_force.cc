#include <deal.II/base/mpi.h>

#include <impm/core/exceptions.h>
#include <impm/materials/newtonian_fluid.h>
#include <impm/particles/shape_functions.h>
#include <impm/postprocess/interface.h>
#include <impm/postprocess/postprocess_tools.h>

namespace impm
{
  /// `force on obstacle`: the fluid's force on the obstacle's faces,
  /// obstacle_force_x/y/z = sum over the faces between fluid cells and
  /// obstacle cells of (p_face n - s_face n) A, n from the fluid into the
  /// obstacle (doc/geometry.md). p_face is the fluid cell's pressure
  /// extrapolated linearly to the face from the cell beyond it in the
  /// face's direction (exact for the hydrostatic pressure), or the cell's
  /// own without one. s_face = 2 mu dev(sym grad v) is the viscous stress of
  /// the nodal velocity at the face's centre: the tangential derivatives
  /// are the fluid cell's Q1 ones on the face; the normal derivative, which
  /// Q1 holds constant across a cell, is extrapolated to the face from the
  /// cell and the one beyond it as the pressure is (exact for a parabolic
  /// profile, the one-sided second-order difference on a uniform grid).
  template <int dim>
  class ObstacleForcePostprocessor : public Postprocessor<dim>
  {
  public:
    std::vector<std::string>
    column_names() const override
    {
      std::vector<std::string> names;
      for (unsigned int d = 0; d < dim; ++d)
        names.push_back(std::string("obstacle_force_") + "xyz"[d]);
      return names;
    }

    void
    initialize(const SimulationState<dim> &state) override
    {
      postprocess_tools::require_cell_fields(state, "force on obstacle");
      if (!state.grid.obstacle.exists())
        throw InputError(
          "Postprocess/List of postprocessors names 'force on obstacle', "
          "which needs an obstacle: Grid/Obstacle/Function expression is 0 "
          "(or > 0.5 nowhere in the box).");
    }

    std::vector<double>
    values(const SimulationState<dim> &state) const override;
  };

  template <int dim>
  std::vector<double>
  ObstacleForcePostprocessor<dim>::values(
    const SimulationState<dim> &state) const
  {
    const auto &table = *state.cells;
    const auto &type  = state.level_set->type;
    const auto &p     = *state.pressure;
    const auto *fluid =
      state.bodies != nullptr ?
        dynamic_cast<const NewtonianFluid<dim> *>(&(*state.bodies)[0]) :
        nullptr;
    // Before the first step (dt = 0) no grid update has made the nodal
    // velocity: the row of t = 0 has the pressure force alone.
    const double mu = fluid != nullptr && state.nodal_velocity != nullptr &&
                          state.dt > 0 ?
                        fluid->viscosity :
                        0.;
    // The nodal velocity with its ghost values: a copy only where they are
    // not valid (a copy per row made each row cost the whole grid).
    const LinearAlgebra::distributed::Vector<double> *nodal =
      state.nodal_velocity;
    LinearAlgebra::distributed::Vector<double> ghosted;
    if (mu > 0 && nodal->get_partitioner()->n_ghost_indices() > 0 &&
        !nodal->has_ghost_elements())
      {
        ghosted = *nodal;
        ghosted.update_ghost_values();
        nodal = &ghosted;
      }
    // The Q1 gradient grad v of cell k at the reference point xi.
    const auto gradient = [&](const unsigned int k, const Point<dim> &xi) {
      std::array<double, dim> inverse_h;
      for (unsigned int d = 0; d < dim; ++d)
        inverse_h[d] = 1. / table.extents[k][d];
      Q1Shape<dim> shape;
      shape.evaluate(xi, inverse_h);
      Tensor<2, dim> G;
      const auto     dof_cell = state.grid.dof_cell(table.cells[k]);
      for (unsigned int v = 0; v < Q1Shape<dim>::n; ++v)
        for (unsigned int i = 0; i < dim; ++i)
          {
            const double v_i = (*nodal)(dof_cell->vertex_dof_index(v, i));
            for (unsigned int j = 0; j < dim; ++j)
              G[i][j] += v_i * shape.gradient[j][v];
          }
      return G;
    };

    std::vector<double> force(dim, 0.);
    for (const unsigned int c : state.level_set->owned_region)
      {
        if (type[c] != CellType::fluid)
          continue;
        for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
          {
            if (f->neighbor >= 0 || f->boundary_id != 2 * dim)
              continue;
            const unsigned int n    = f->direction;
            const double       sign = f->upper ? 1. : -1.; // into the solid
            // The cell beyond c, away from the face, on c's level, and the
            // factor that extrapolates from the two centres to the face.
            int    beyond = -1;
            double factor = 0;
            for (auto g = table.faces_begin(c); g != table.faces_end(c); ++g)
              if (g->direction == f->direction && g->upper != f->upper &&
                  g->neighbor >= 0 && g->relation == 0 &&
                  type[g->neighbor] == CellType::fluid)
                {
                  beyond = g->neighbor;
                  factor = 0.5 * table.extents[c][n] / g->distance;
                }
            const double p_face =
              beyond < 0 ? p[c] : p[c] + factor * (p[c] - p[beyond]);
            force[n] += sign * p_face * f->area;
            if (mu == 0)
              continue;

            Point<dim> xi;
            for (unsigned int d = 0; d < dim; ++d)
              xi[d] = d == n ? (f->upper ? 1. : 0.) : 0.5;
            Tensor<2, dim> G = gradient(c, xi);
            if (beyond >= 0)
              {
                // In the cell beyond, at the centre of its face to c.
                const Tensor<2, dim> G_beyond = gradient(beyond, xi);
                for (unsigned int i = 0; i < dim; ++i)
                  G[i][n] += factor * (G[i][n] - G_beyond[i][n]);
              }
            const SymmetricTensor<2, dim> s =
              fluid->deviatoric_stress(symmetrize(G));
            for (unsigned int i = 0; i < dim; ++i)
              force[i] -= sign * s[i][n] * f->area;
          }
      }
    Utilities::MPI::sum(force, state.grid.communicator, force);
    return force;
  }

  IMPM_REGISTER_POSTPROCESSOR(
    ObstacleForcePostprocessor,
    "force on obstacle",
    "obstacle_force_x, obstacle_force_y[, obstacle_force_z]: the fluid's "
    "force on the faces of Grid/Obstacle, pressure and viscous stress (N, "
    "per metre of depth in 2D); iMPM or WCMPM.")
} // namespace impm
