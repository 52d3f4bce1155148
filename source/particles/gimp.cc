#include <impm/particles/gimp.h>

#include <cmath>

namespace impm
{
  template <int dim>
  void
  GIMPInterpolation<dim>::weight_1d(const double xi,
                                    const double h,
                                    const double l,
                                    double      &value,
                                    double      &derivative)
  {
    const double a = std::abs(xi);
    const double s = xi < 0 ? -1. : 1.;
    if (a < l)
      {
        value      = 1 - (xi * xi + l * l) / (2 * h * l);
        derivative = -xi / (h * l);
      }
    else if (a <= h - l)
      {
        value      = 1 - a / h;
        derivative = -s / h;
      }
    else if (a < h + l)
      {
        value      = (h + l - a) * (h + l - a) / (4 * h * l);
        derivative = -s * (h + l - a) / (2 * h * l);
      }
    else
      value = derivative = 0;
  }

  template <int dim>
  void
  GIMPInterpolation<dim>::update(const CellTable<dim>      &cells,
                                 const BackgroundGrid<dim> &grid)
  {
    if (table == &cells && generation == cells.generation && !lattice.empty())
      return;
    table      = &cells;
    generation = cells.generation;
    std::array<std::array<types::global_dof_index, dim>, n_lattice> none;
    for (auto &node : none)
      node.fill(invalid);
    lattice.assign(cells.n_cells(), none);
    std::vector<types::global_dof_index> dofs(grid.fe.n_dofs_per_cell());
    for (unsigned int c = 0; c < cells.n_cells(); ++c)
      {
        if (!cells.relevant[c])
          continue;
        const double h = cells.extents[c][0];
        for (auto k = cells.vertex_neighbors_begin(c);
             k != cells.vertex_neighbors_end(c);
             ++k)
          {
            const auto &cell = cells.cells[*k];
            grid.dof_cell(cell)->get_dof_indices(dofs);
            for (unsigned int v = 0; v < GeometryInfo<dim>::vertices_per_cell;
                 ++v)
              {
                unsigned int a = 0, stride = 1;
                for (unsigned int d = 0; d < dim; ++d, stride *= 4)
                  {
                    const long i =
                      std::lround((cell->vertex(v)[d] - cells.lower[c][d]) / h);
                    a += static_cast<unsigned int>(i + 1) * stride;
                  }
                for (unsigned int comp = 0; comp < dim; ++comp)
                  lattice[c][a][comp] = dofs[grid.local_dof[v][comp]];
              }
          }
      }
  }

  template <int dim>
  void
  GIMPInterpolation<dim>::evaluate(const unsigned int c,
                                   const Point<dim>  &x,
                                   const double       l,
                                   Weights           &w) const
  {
    const double h = table->extents[c][0];
    // Per direction the 1D weights of the lattice nodes -1..2.
    std::array<std::array<double, 4>, dim> value, derivative;
    for (unsigned int d = 0; d < dim; ++d)
      for (int i = -1; i <= 2; ++i)
        weight_1d(x[d] - (table->lower[c][d] + i * h),
                  h,
                  l,
                  value[d][i + 1],
                  derivative[d][i + 1]);
    w.n                         = 0;
    double                  sum = 0;
    std::array<double, dim> gradient_sum{};
    for (unsigned int a = 0; a < n_lattice; ++a)
      {
        std::array<unsigned int, dim> i;
        double                        v = 1;
        for (unsigned int d = 0, rest = a; d < dim; ++d, rest /= 4)
          {
            i[d] = rest % 4;
            v *= value[d][i[d]];
          }
        if (v == 0 || lattice[c][a][0] == invalid)
          continue;
        const unsigned int k = w.n++;
        w.dofs[k]            = lattice[c][a].data();
        w.value[k]           = v;
        for (unsigned int d = 0; d < dim; ++d)
          {
            double g = derivative[d][i[d]];
            for (unsigned int e = 0; e < dim; ++e)
              if (e != d)
                g *= value[e][i[e]];
            w.gradient[k][d] = g;
            gradient_sum[d] += g;
          }
        sum += v;
      }
    if (std::abs(sum - 1) > 1e-12) // nodes beyond a wall: S / sum S
      for (unsigned int k = 0; k < w.n; ++k)
        {
          for (unsigned int d = 0; d < dim; ++d)
            w.gradient[k][d] = w.gradient[k][d] / sum -
                               w.value[k] * gradient_sum[d] / (sum * sum);
          w.value[k] /= sum;
        }
  }

  template class GIMPInterpolation<1>;
  template class GIMPInterpolation<2>;
  template class GIMPInterpolation<3>;
} // namespace impm
