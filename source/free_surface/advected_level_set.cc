#include <deal.II/base/mpi.h>

#include <impm/free_surface/advected_level_set.h>
#include <impm/core/exceptions.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace impm
{
  namespace
  {
    /**
     * The third-order WENO derivative (Jiang & Peng 2000, the r = 2 case of
     * Jiang & Shu 1996) from the one-sided differences v1, v2, v3 of the
     * upwind-biased stencil: v2 across the upwind face, v1 one face further
     * upwind, v3 across the downwind face. The candidates are
     * q0 = (3 v2 - v1) / 2 and q1 = (v2 + v3) / 2 with the linear weights
     * 1/3 and 2/3 (their mix is the third-order upwind difference) and the
     * smoothness indicators (v2 - v1)^2 and (v3 - v2)^2. epsilon scales
     * with the differences so that the weights do not depend on the units
     * of phi.
     */
    inline double
    weno3(const double v1, const double v2, const double v3)
    {
      const double epsilon =
        1e-6 * std::max(std::max(v1 * v1, v2 * v2), v3 * v3) + 1e-99;
      const double b0 = (v2 - v1) * (v2 - v1) + epsilon;
      const double b1 = (v3 - v2) * (v3 - v2) + epsilon;
      // w0 = alpha0 / (alpha0 + alpha1), alpha_k = gamma_k / b_k^2.
      const double w0 = b1 * b1 / (b1 * b1 + 2 * b0 * b0);
      return 0.5 * (v2 + v3) + w0 * (v2 - 0.5 * (v1 + v3));
    }
  } // namespace

  template <int dim>
  void
  AdvectedLevelSet<dim>::check_uniform(const CellTable<dim> &table)
  {
    // Only owned cells: the levels of artificial cells behind a ghost say
    // nothing about the grid.
    unsigned int refined = 0;
    for (const unsigned int c : table.owned_cells)
      for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
        if (f->relation != 3 &&
            (f->relation != 0 ||
             std::abs(table.extents[f->neighbor][f->direction] -
                      table.extents[c][f->direction]) >
               1e-10 * table.extents[c][f->direction]))
          refined = 1;
    if (Utilities::MPI::max(refined, table.communicator) != 0)
      throw InputError(
        "Incompressible/Free surface = advected level set needs a grid "
        "without refinement (all cells of one size): the WENO and "
        "reinitialisation stencils of seed 1 eq. 35-36 are those of a "
        "uniform grid, but this grid has cells of different sizes side by "
        "side.");
  }

  template <int dim>
  void
  AdvectedLevelSet<dim>::update_cache(const CellTable<dim> &table) const
  {
    if (cached_table == &table && cached_generation == table.generation &&
        cached_n_cells == table.n_cells())
      return;
    check_uniform(table);
    cached_table      = &table;
    cached_generation = table.generation;
    cached_n_cells    = table.n_cells();

    const unsigned int n = table.n_cells();
    neighbors.assign(2 * dim * n, -1);
    inverse_h.assign(dim * n, 0.);
    double h = std::numeric_limits<double>::max();
    for (unsigned int c = 0; c < n; ++c)
      {
        if (!table.relevant[c])
          continue;
        for (unsigned int d = 0; d < dim; ++d)
          inverse_h[c * dim + d] = 1. / table.extents[c][d];
        // Ghost cells can border coarser artificial cells; only the
        // neighbours of owned cells are used.
        for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
          if (f->relation == 0)
            neighbors[2 * (c * dim + f->direction) + f->upper] = f->neighbor;
        if (table.owned[c])
          h = std::min(h,
                       *std::min_element(table.extents[c].begin(),
                                         table.extents[c].end()));
      }
    h_min = Utilities::MPI::min(h, table.communicator);

    differences.assign(2 * dim * n, 0.);
    phi_start.assign(n, 0.);
    phi_previous.assign(n, 0.);
    subcell_distance.assign(n, 0.);
    next_to_surface.assign(n, 0);
  }

  template <int dim>
  void
  AdvectedLevelSet<dim>::advect(const CellTable<dim>              &table,
                                const std::vector<Tensor<1, dim>> &velocity,
                                const double                       dt,
                                std::vector<double>               &phi) const
  {
    update_cache(table);
    AssertDimension(phi.size(), table.n_cells());
    AssertDimension(velocity.size(), table.n_cells());

    // Sub-steps: the largest sum_d |v_d| / h_d over the owned cells.
    double rate = 0;
    for (const unsigned int c : table.owned_cells)
      {
        double r = 0;
        for (unsigned int d = 0; d < dim; ++d)
          r += std::abs(velocity[c][d]) * inverse_h[c * dim + d];
        rate = std::max(rate, r); // max() would drop a NaN
        if (!std::isfinite(r))
          rate = std::numeric_limits<double>::infinity();
      }
    rate = Utilities::MPI::max(rate, table.communicator);
    if (!std::isfinite(rate))
      throw RunFailure("The advected level set (seed 1 eq. 35) got a "
                       "non-finite velocity.");
    if (rate == 0 || dt <= 0)
      return;
    const unsigned int n_substeps =
      std::max(1., std::ceil(dt * rate / cfl * (1 - 1e-12)));
    const double dt_sub = dt / n_substeps;

    // One RK stage: phi = a phi_start + (1 - a) (phi + dt_sub L(phi)),
    // L(phi) = -v . grad phi by WENO3. phi (owned and ghost) is read only
    // by the differences, so the owned entries are updated in place.
    const auto stage = [&](const double a) {
      for (const unsigned int c : table.owned_cells)
        for (unsigned int d = 0; d < dim; ++d)
          {
            const unsigned int k  = 2 * (c * dim + d);
            const int          lo = neighbors[k];
            const int          up = neighbors[k + 1];
            const double       ih = inverse_h[c * dim + d];
            differences[k]        = lo >= 0 ? (phi[c] - phi[lo]) * ih : 0.;
            differences[k + 1]    = up >= 0 ? (phi[up] - phi[c]) * ih : 0.;
          }
      table.exchange_to_ghosts(differences, 2 * dim);
      for (const unsigned int c : table.owned_cells)
        {
          double dphi_dt = 0;
          for (unsigned int d = 0; d < dim; ++d)
            {
              const double       v = velocity[c][d];
              const unsigned int k = 2 * (c * dim + d);
              if (v > 0)
                {
                  // phi_x^-: stencil i-2 .. i+1; beyond the boundary the
                  // extrapolated phi is constant.
                  const int lo = neighbors[k];
                  dphi_dt -=
                    v * weno3(lo >= 0 ? differences[2 * (lo * dim + d)] : 0.,
                              differences[k],
                              differences[k + 1]);
                }
              else if (v < 0)
                {
                  // phi_x^+: stencil i-1 .. i+2.
                  const int up = neighbors[k + 1];
                  dphi_dt -=
                    v *
                    weno3(up >= 0 ? differences[2 * (up * dim + d) + 1] : 0.,
                          differences[k + 1],
                          differences[k]);
                }
            }
          phi[c] = a * phi_start[c] + (1 - a) * (phi[c] + dt_sub * dphi_dt);
        }
      table.exchange_to_ghosts(phi);
    };

    for (unsigned int step = 0; step < n_substeps; ++step)
      {
        std::copy(phi.begin(), phi.end(), phi_start.begin());
        // RK3-TVD (Shu & Osher 1988).
        stage(0.);
        stage(0.75);
        stage(1. / 3.);
      }
  }

  template <int dim>
  void
  AdvectedLevelSet<dim>::reinitialize(const CellTable<dim> &table,
                                      std::vector<double>  &phi,
                                      const unsigned int    n_iterations) const
  {
    update_cache(table);
    AssertDimension(phi.size(), table.n_cells());
    if (n_iterations == 0)
      return;
    const double dtau = dtau_over_h * h_min;
    std::copy(phi.begin(), phi.end(), phi_start.begin());
    const std::vector<double> &phi0 = phi_start;

    // The cells next to the surface (a face neighbour of the other sign of
    // phi0, or phi0 = 0) and their distance D = phi0 / |grad phi0| (Russo &
    // Smereka 2000). |grad phi0| is the central gradient, but never less
    // than a one-sided difference: their 1D safeguard for a phi0 steep on
    // one side only (and for a central difference that vanishes). The 1D
    // formula applied per direction instead (the largest of the central and
    // one-sided differences in each direction) overestimates |grad phi0|
    // by up to 20% where the surface is diagonal to the grid: called
    // repeatedly it deformed a circle by up to 0.9 cells at 64^2 .. 256^2
    // cells, and called every step of the rotation test it let the circle
    // grow by 74%.
    for (const unsigned int c : table.owned_cells)
      {
        const double p         = phi0[c];
        bool         near      = false;
        double       central2  = 0;
        double       one_sided = 0;
        for (unsigned int d = 0; d < dim; ++d)
          {
            const int    lo = neighbors[2 * (c * dim + d)];
            const int    up = neighbors[2 * (c * dim + d) + 1];
            const double pl = lo >= 0 ? phi0[lo] : p;
            const double pu = up >= 0 ? phi0[up] : p;
            near = near || (lo >= 0 && pl * p <= 0) || (up >= 0 && pu * p <= 0);
            const double ih = inverse_h[c * dim + d];
            central2 += 0.25 * (pu - pl) * (pu - pl) * ih * ih;
            one_sided =
              std::max(one_sided,
                       std::max(std::abs(pu - p), std::abs(p - pl)) * ih);
          }
        next_to_surface[c] = near;
        if (near)
          subcell_distance[c] =
            p == 0 ? 0. : p / std::max(std::sqrt(central2), one_sided);
      }

    for (unsigned int iteration = 0; iteration < n_iterations; ++iteration)
      {
        std::copy(phi.begin(), phi.end(), phi_previous.begin());
        const std::vector<double> &old = phi_previous;
        for (const unsigned int c : table.owned_cells)
          {
            const double s = phi0[c] > 0 ? 1. : (phi0[c] < 0 ? -1. : 0.);
            if (next_to_surface[c])
              {
                // The subcell fix: relax phi towards D over one cell.
                double ih = 0;
                for (unsigned int d = 0; d < dim; ++d)
                  ih = std::max(ih, inverse_h[c * dim + d]);
                phi[c] =
                  old[c] -
                  dtau * ih * (s * std::abs(old[c]) - subcell_distance[c]);
                continue;
              }
            // Godunov's upwind |grad phi| for the sign of phi0.
            double g2 = 0;
            for (unsigned int d = 0; d < dim; ++d)
              {
                const int    lo = neighbors[2 * (c * dim + d)];
                const int    up = neighbors[2 * (c * dim + d) + 1];
                const double ih = inverse_h[c * dim + d];
                const double a  = lo >= 0 ? (old[c] - old[lo]) * ih : 0.;
                const double b  = up >= 0 ? (old[up] - old[c]) * ih : 0.;
                const double a2 = s > 0 ? std::max(a, 0.) : std::min(a, 0.);
                const double b2 = s > 0 ? std::min(b, 0.) : std::max(b, 0.);
                g2 += std::max(a2 * a2, b2 * b2);
              }
            phi[c] = old[c] - dtau * s * (std::sqrt(g2) - 1);
          }
        table.exchange_to_ghosts(phi);
      }
  }

  template class AdvectedLevelSet<1>;
  template class AdvectedLevelSet<2>;
  template class AdvectedLevelSet<3>;
} // namespace impm
