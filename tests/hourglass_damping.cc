// Hourglass damping (seed 1 section 5.2, eq. 52-53) on a grid full of
// fluid, in 2D and 3D. Checked against the prediction of eq. 53 with the
// nodal mean of HourglassDamping:
//   - a pure hourglass field v_c = (-1)^(i+j) (and in 3D (-1)^(i+j+k), the
//     xyz mode, and (-1)^(j+k), a yz mode) is multiplied by exactly
//     1 - 2^dim alpha_h at every node;
//   - a linear field is left untouched (to round-off);
//   - the two combined: only the hourglass part is damped.
#include <deal.II/dofs/dof_tools.h>

#include <impm/methods/impm/incompressible.h>

#include "tests.h"

template <int dim>
void
check()
{
  const double       alpha = 0.05, h = 0.25;
  std::ostringstream prm;
  prm << "set Dimension = " << dim << "\n"
      << "set Method = iMPM\n"
      << "subsection Grid\n"
      << "  set Upper corner = " << (dim == 2 ? "1,1" : "1,1,1") << "\n"
      << "  set Cell size = " << h << "\n"
      << "end\n"
      << "subsection Material\n  set Model = Newtonian fluid\nend\n"
      << "subsection Incompressible\n  set Hourglass damping = " << alpha
      << "\nend\n"
      << "subsection Material points\n  subsection Region\n"
      << "    set Function expression = 1\n  end\nend\n"
      << "subsection Postprocess\n  set Output format = none\nend\n";
  std::ostringstream progress;
  auto               sim = make_simulator<dim>(prm.str(), "run", progress);
  sim->setup();
  auto &grid = sim->get_grid();
  auto &v    = sim->get_method().transfer().velocity_new;
  auto &hourglass =
    dynamic_cast<impm::Methods::Incompressible<dim> &>(sim->get_method())
      .get_incompressible_mpm()
      .hourglass;

  std::map<types::global_dof_index, Point<dim>> support;
  DoFTools::map_dofs_to_support_points(grid.mapping, grid.dof_handler, support);
  // The component of each dof from the finite element.
  std::vector<unsigned int>            dof_component(grid.dof_handler.n_dofs());
  std::vector<types::global_dof_index> dofs(grid.fe.n_dofs_per_cell());
  for (const auto &cell : grid.dof_handler.active_cell_iterators())
    {
      cell->get_dof_indices(dofs);
      for (unsigned int k = 0; k < dofs.size(); ++k)
        dof_component[dofs[k]] = grid.fe.system_to_component_index(k).first;
    }

  const auto sign = [&](const Point<dim> &x, const unsigned int mask) {
    int s = 0;
    for (unsigned int d = 0; d < dim; ++d)
      if ((mask >> d) & 1)
        s += static_cast<int>(std::round(x[d] / h));
    return s % 2 == 0 ? 1. : -1.;
  };
  const auto linear = [&](const Point<dim> &x, const unsigned int c) {
    double value = 0.3 + c;
    for (unsigned int d = 0; d < dim; ++d)
      value += (0.7 * d + 0.2 * c + 0.1) * x[d];
    return value;
  };

  std::vector<std::pair<std::string, unsigned int>> modes = {{"xy mode", 3u}};
  if (dim == 3)
    {
      modes.push_back({"xyz mode", 7u});
      modes.push_back({"yz mode", 6u});
    }
  const double predicted = 1. - (1u << dim) * alpha;
  for (const auto &[name, mask] : modes)
    for (const bool with_linear : {false, true})
      {
        for (const auto &[i, x] : support)
          v(i) =
            sign(x, mask) + (with_linear ? linear(x, dof_component[i]) : 0.);
        v.update_ghost_values();
        hourglass.apply(grid,
                        sim->get_cells(),
                        sim->get_points().occupied_cells(),
                        v);
        double worst = 0;
        for (const auto &[i, x] : support)
          worst = std::max(worst,
                           std::abs(
                             v(i) - predicted * sign(x, mask) -
                             (with_linear ? linear(x, dof_component[i]) : 0.)));
        deallog << dim << "D " << name << (with_linear ? " + linear" : "")
                << ": factor " << predicted
                << " at every node: " << yes_no(worst < 1e-12) << std::endl;
      }
  for (const auto &[i, x] : support)
    v(i) = linear(x, dof_component[i]);
  v.update_ghost_values();
  hourglass.apply(grid,
                  sim->get_cells(),
                  sim->get_points().occupied_cells(),
                  v);
  double worst = 0;
  for (const auto &[i, x] : support)
    worst = std::max(worst, std::abs(v(i) - linear(x, dof_component[i])));
  deallog << dim << "D linear field untouched: " << yes_no(worst < 1e-12)
          << std::endl;
}

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check<2>();
  check<3>();
}
