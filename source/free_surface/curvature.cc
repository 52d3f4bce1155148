#include <impm/free_surface/curvature.h>

#include <algorithm>
#include <cmath>

namespace impm
{
  namespace
  {
    /// The quadratic basis of eq. 39 at the scaled offset s: 1, s_d, then
    /// s_d s_e for d <= e.
    template <int dim, unsigned int n>
    inline void
    quadratic_basis(const std::array<double, dim> &s, std::array<double, n> &b)
    {
      b[0] = 1;
      for (unsigned int d = 0; d < dim; ++d)
        b[1 + d] = s[d];
      unsigned int k = 1 + dim;
      for (unsigned int d = 0; d < dim; ++d)
        for (unsigned int e = d; e < dim; ++e)
          b[k++] = s[d] * s[e];
    }

    /// Solves the symmetric positive definite n x n system M a = r in place
    /// (Cholesky); false if M is singular (too few points).
    template <unsigned int n>
    bool
    cholesky_solve(std::array<std::array<double, n>, n> &M,
                   std::array<double, n>                &r)
    {
      double scale = 0;
      for (unsigned int i = 0; i < n; ++i)
        scale = std::max(scale, M[i][i]);
      for (unsigned int j = 0; j < n; ++j)
        {
          double diagonal = M[j][j];
          for (unsigned int k = 0; k < j; ++k)
            diagonal -= M[j][k] * M[j][k];
          if (!(diagonal > 1e-12 * scale))
            return false;
          M[j][j] = std::sqrt(diagonal);
          for (unsigned int i = j + 1; i < n; ++i)
            {
              double sum = M[i][j];
              for (unsigned int k = 0; k < j; ++k)
                sum -= M[i][k] * M[j][k];
              M[i][j] = sum / M[j][j];
            }
        }
      for (unsigned int i = 0; i < n; ++i) // L y = r
        {
          for (unsigned int k = 0; k < i; ++k)
            r[i] -= M[i][k] * r[k];
          r[i] /= M[i][i];
        }
      for (unsigned int i = n; i-- > 0;) // L^T a = y
        {
          for (unsigned int k = i + 1; k < n; ++k)
            r[i] -= M[k][i] * r[k];
          r[i] /= M[i][i];
        }
      return true;
    }
  } // namespace

  template <int dim>
  void
  Curvature<dim>::compute(const CellTable<dim> &table,
                          const LevelSet<dim>  &level_set)
  {
    constexpr unsigned int n    = 1 + dim + dim * (dim + 1) / 2; // eq. 39
    const auto            &phi  = level_set.phi;
    const auto            &type = level_set.type;
    kappa.assign(table.n_cells(), 0.);
    if constexpr (dim == 1)
      return; // a point has no curvature
    for (const unsigned int c : level_set.owned_region)
      {
        // Next to the surface: a neighbour of the other type, or a fluid
        // cell at the box (air may lie behind it).
        bool near_surface = false;
        // The walls the cell touches: (direction, wall coordinate).
        std::array<std::pair<unsigned int, double>, dim> walls;
        unsigned int                                     n_walls = 0;
        for (auto f = table.faces_begin(c); f != table.faces_end(c); ++f)
          if (f->neighbor < 0)
            {
              near_surface |= type[c] == CellType::fluid;
              bool seen = false;
              for (unsigned int w = 0; w < n_walls; ++w)
                seen |= walls[w].first == f->direction;
              if (!seen)
                walls[n_walls++] = {f->direction,
                                    table.lower[c][f->direction] +
                                      (f->upper ? table.extents[c][f->direction]
                                                : 0.)};
            }
          else
            near_surface |= type[f->neighbor] != type[c];
        if (!near_surface)
          continue;

        // Normal equations of the least-squares fit (eq. 39) in offsets
        // scaled by the cell's extents, over the stencil and its mirror
        // images at the walls.
        std::array<std::array<double, n>, n> M{};
        std::array<double, n>                r{};
        std::array<double, n>                b;
        for (auto k = table.vertex_neighbors_begin(c);
             k != table.vertex_neighbors_end(c);
             ++k)
          for (unsigned int mask = 0; mask < (1u << n_walls); ++mask)
            {
              Point<dim> x = table.centres[*k];
              for (unsigned int w = 0; w < n_walls; ++w)
                if ((mask >> w) & 1)
                  x[walls[w].first] = 2 * walls[w].second - x[walls[w].first];
              std::array<double, dim> s;
              for (unsigned int d = 0; d < dim; ++d)
                s[d] = (x[d] - table.centres[c][d]) / table.extents[c][d];
              quadratic_basis<dim, n>(s, b);
              for (unsigned int i = 0; i < n; ++i)
                {
                  r[i] += b[i] * phi[*k];
                  for (unsigned int j = 0; j < n; ++j)
                    M[i][j] += b[i] * b[j];
                }
            }
        if (!cholesky_solve<n>(M, r))
          continue;

        // Back to physical units: gradient q and Hessian H at the centre;
        // kappa = (|q|^2 tr H - q.H.q) / |q|^3 (eq. 38).
        Tensor<1, dim> q;
        Tensor<2, dim> H;
        for (unsigned int d = 0; d < dim; ++d)
          q[d] = r[1 + d] / table.extents[c][d];
        unsigned int k = 1 + dim;
        for (unsigned int d = 0; d < dim; ++d)
          for (unsigned int e = d; e < dim; ++e, ++k)
            H[d][e] = H[e][d] = (d == e ? 2. : 1.) * r[k] /
                                (table.extents[c][d] * table.extents[c][e]);
        // The grid resolves no surface bent more sharply than a sphere of
        // one cell's radius; where a sheet or a droplet is thinner, |q| -> 0
        // and eq. 38 would diverge.
        const double q2 = q.norm_square();
        const double kappa_max =
          (dim - 1) /
          *std::min_element(table.extents[c].begin(), table.extents[c].end());
        if (q2 > 0)
          kappa[c] = std::max(-kappa_max,
                              std::min(kappa_max,
                                       (q2 * trace(H) - q * (H * q)) /
                                         (q2 * std::sqrt(q2))));
      }
    table.exchange_to_ghosts(kappa);
  }

  template class Curvature<1>;
  template class Curvature<2>;
  template class Curvature<3>;
} // namespace impm
