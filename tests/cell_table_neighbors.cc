// CellTable (grid/cell_table.h) builds each cell's vertex neighbours from its
// own flat vertex-to-cell lists and each cell's extents from its vertices.
// Checked against deal.II's GridTools::vertex_to_cell_map() (the cells at a
// vertex, with those at a hanging vertex of their faces and, in 3D, edges)
// and TriaAccessor::extent_in_direction(), exactly, on grids with hanging
// nodes: a square and a cube refined twice, then refined again in a corner
// and once more inside that corner (2:1 across faces and edges).
#include <deal.II/base/mpi.h>

#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/tria.h>

#include <impm/grid/cell_table.h>

#include <algorithm>

#include "tests.h"

namespace
{
  template <int dim>
  void
  check()
  {
    Triangulation<dim> tria;
    GridGenerator::hyper_cube(tria, 0., 1.);
    tria.refine_global(2);
    for (unsigned int pass = 0; pass < 2; ++pass)
      {
        for (const auto &cell : tria.active_cell_iterators())
          {
            bool corner = true;
            for (unsigned int d = 0; d < dim; ++d)
              corner = corner && cell->center()[d] < (pass == 0 ? 0.5 : 0.25);
            if (corner)
              cell->set_refine_flag();
          }
        tria.execute_coarsening_and_refinement();
      }

    impm::CellTable<dim> table;
    table.update(tria);
    const auto   expected = GridTools::vertex_to_cell_map(tria);
    unsigned int wrong_neighbors = 0, wrong_extents = 0;
    for (const auto &cell : tria.active_cell_iterators())
      {
        const unsigned int        c = cell->active_cell_index();
        std::vector<unsigned int> list;
        for (const unsigned int v : cell->vertex_indices())
          for (const auto &other : expected[cell->vertex_index(v)])
            if (other->active_cell_index() != c)
              list.push_back(other->active_cell_index());
        std::sort(list.begin(), list.end());
        list.erase(std::unique(list.begin(), list.end()), list.end());
        list.insert(list.begin(), c);
        const std::vector<unsigned int> built(table.vertex_neighbors_begin(c),
                                              table.vertex_neighbors_end(c));
        wrong_neighbors += built != list;
        for (unsigned int d = 0; d < dim; ++d)
          wrong_extents += table.extents[c][d] != cell->extent_in_direction(d);
      }
    deallog << dim << "D: " << tria.n_active_cells() << " cells, hanging nodes "
            << yes_no(tria.has_hanging_nodes())
            << "; cells whose vertex neighbours differ from deal.II's: "
            << wrong_neighbors
            << "; extents that differ from extent_in_direction: "
            << wrong_extents << std::endl;
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check<2>();
  check<3>();
}
