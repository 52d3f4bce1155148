#pragma once

#include <deal.II/base/mpi.h>
#include <deal.II/base/point.h>

#include <deal.II/grid/tria.h>

#include <impm/grid/background_grid.h>

#include <array>
#include <functional>
#include <boost/signals2/connection.hpp>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * The geometry and connectivity of the active cells (locally owned and
   * ghost) that the cell-centred fields of iMPM need: centres, extents, the
   * face neighbours with the face area and the centre-to-centre distance
   * (several finer neighbours behind a hanging face), and the cells that
   * share a vertex. Indexed by active_cell_index; rebuilt on first use after
   * any change of the triangulation (refinement, repartitioning).
   *
   * Cell-centred fields themselves are plain std::vectors indexed the same
   * way; exchange_to_ghosts() copies the owners' values onto the ghosts.
   *
   * Built from a BackgroundGrid, the table leaves out its solid cells
   * (BackgroundGrid::is_solid()): they are neither owned nor relevant here,
   * have no faces and are nobody's vertex neighbour, and a box cell's face
   * towards one is a boundary face of the box. They are listed apart, with
   * the box cells they touch (for the refinement that keeps them as fine).
   */
  template <int dim>
  class CellTable
  {
  public:
    /// One face of a cell towards one neighbour (or the boundary).
    struct Face
    {
      int           neighbor;    ///< active cell index, or -1 at the boundary
      unsigned char direction;   ///< the coordinate the face is normal to
      unsigned char upper;       ///< 1 if the face is the cell's upper one
      /// At the boundary: the box's face 0..2 dim-1, or 2 dim for the
      /// obstacle's (BackgroundGrid::boundary_types).
      unsigned char boundary_id;
      /// The neighbour is on the same level (0), coarser (1), finer (2);
      /// 3 at the boundary.
      unsigned char relation;
      double        area;     ///< the (sub)face area
      double        distance; ///< centre-to-centre (boundary: extent)
      /// At a hanging face (relation 1 or 2): the fine cells on it,
      /// group_cells[group_begin .. group_end), each with the area fraction
      /// 1 / 2^(dim-1); the coarse cell is `neighbor` (relation 1) or this
      /// cell (relation 2).
      unsigned int group_begin = 0, group_end = 0;
    };

    CellTable() = default;
    ~CellTable();
    CellTable(const CellTable &) = delete;
    CellTable &
    operator=(const CellTable &) = delete;

    /// Rebuilds the table if the grid changed since the last call.
    void
    update(const BackgroundGrid<dim> &grid);

    /// The same for a triangulation without solid cells.
    void
    update(const Triangulation<dim> &tria);

    /// Incremented at every rebuild (for caches built on the table).
    unsigned int generation = 0;

    unsigned int
    n_cells() const
    {
      return cells.size();
    }

    /// The faces of cell @p c: faces[face_start[c] .. face_start[c+1]).
    const Face *
    faces_begin(const unsigned int c) const
    {
      return faces.data() + face_start[c];
    }
    const Face *
    faces_end(const unsigned int c) const
    {
      return faces.data() + face_start[c + 1];
    }

    /// The fine cells of a hanging face (see Face::group_begin).
    std::vector<unsigned int> group_cells;

    /// The cells sharing a vertex with @p c, @p c included.
    const unsigned int *
    vertex_neighbors_begin(const unsigned int c) const
    {
      return vertex_neighbors.data() + vertex_neighbor_start[c];
    }
    const unsigned int *
    vertex_neighbors_end(const unsigned int c) const
    {
      return vertex_neighbors.data() + vertex_neighbor_start[c + 1];
    }

    /// Whether the closed box of cell @p c holds @p p.
    bool
    contains(const unsigned int c, const Point<dim> &p) const
    {
      for (unsigned int d = 0; d < dim; ++d)
        if (p[d] < lower[c][d] || p[d] > lower[c][d] + extents[c][d])
          return false;
      return true;
    }

    /// The index of the cell (among @p c and its vertex neighbours) whose
    /// closed box holds @p p, or -1.
    int
    find_near(const unsigned int c, const Point<dim> &p) const;

    /**
     * Copies the owners' values of @p data (@p block entries per cell,
     * those of cell c at block c .. block c + block - 1) onto the ghost
     * cells. Collective. Point-to-point messages to the neighbouring ranks
     * along a pattern built at the first call after a rebuild
     * (doc/adaptivity_and_parallel.md, "Ghosts"): deal.II's
     * GridTools::exchange_cell_data_to_ghosts finds the cells by their
     * CellId and visits every cell of the grid in every call, which made
     * the level set's fixed-point iteration four times slower on two
     * ranks than on one.
     */
    template <typename T>
    void
    exchange_to_ghosts(std::vector<T> &data, const unsigned int block = 1) const;

    /**
     * Gives every ghost cell the bytes that its owner's @p pack(c, buffer)
     * appends to the buffer for its cell c (any number per cell): those of
     * ghost cell k are received[start[k] .. start[k + 1]), and the range is
     * empty for every other cell. Collective, along the pattern of
     * exchange_to_ghosts(). The level set sends the points' domains this
     * way instead of deal.II's ghost particles, whose exchange visits every
     * cell of the grid.
     */
    void
    exchange_bytes_to_ghosts(
      const std::function<void(unsigned int, std::vector<char> &)> &pack,
      std::vector<std::size_t>                                     &start,
      std::vector<char> &received) const;

    std::vector<typename Triangulation<dim>::active_cell_iterator> cells;
    std::vector<Point<dim>>                                        centres;
    std::vector<Point<dim>>                                        lower;
    std::vector<std::array<double, dim>>                           extents;
    /// 1 for locally owned cells, 0 for ghost and artificial ones.
    std::vector<unsigned char> owned;
    /// 1 for locally owned and ghost cells.
    std::vector<unsigned char> relevant;
    /// The triangulation's communicator (MPI_COMM_SELF for a serial one).
    MPI_Comm communicator = MPI_COMM_SELF;
    /// The locally owned cells, in the triangulation's order.
    std::vector<unsigned int> owned_cells;
    /// The ghost cells, in the triangulation's order.
    std::vector<unsigned int> ghost_cells;
    /// 1 for the solid cells (locally owned or ghost).
    std::vector<unsigned char> solid;
    /// The locally owned solid cells.
    std::vector<unsigned int> owned_solid_cells;

    /// The box cells (owned or ghost) sharing a vertex with solid cell @p s.
    const unsigned int *
    solid_contacts_begin(const unsigned int s) const
    {
      return contacts.data() + contact_start[s];
    }
    const unsigned int *
    solid_contacts_end(const unsigned int s) const
    {
      return contacts.data() + contact_start[s + 1];
    }

  private:
    void
    build(const Triangulation<dim> &tria, const BackgroundGrid<dim> *grid);

    const Triangulation<dim>   *triangulation = nullptr;
    const BackgroundGrid<dim>  *solid_grid    = nullptr;
    bool                        changed       = true;
    boost::signals2::connection connection;
    std::vector<unsigned int>   face_start;
    std::vector<Face>           faces;
    std::vector<unsigned int>   vertex_neighbor_start;
    std::vector<unsigned int>   vertex_neighbors;
    std::vector<unsigned int>   contact_start;
    std::vector<unsigned int>   contacts;

    /// The ghost exchange of exchange_to_ghosts(): per neighbouring rank
    /// the owned cells it needs and the ghost cells it owns, both in the
    /// order of the owner's indices, and the message buffers.
    struct GhostExchange
    {
      /// The table generation it was built for (0: none).
      unsigned int                           generation = 0;
      std::vector<int>                       send_ranks, receive_ranks;
      std::vector<std::vector<unsigned int>> send_cells, receive_cells;
      std::vector<std::vector<char>>         send_buffers, receive_buffers;
      std::vector<MPI_Request>               requests;
    };
    mutable GhostExchange ghost_exchange;

    /// Builds ghost_exchange for this generation of the table (collective:
    /// every rank's table changes with the grid, so every rank calls it at
    /// the same exchange).
    void
    update_ghost_exchange() const;
  };
} // namespace impm
