#include <deal.II/base/mpi.h>

#include <deal.II/distributed/tria_base.h>
#include <deal.II/grid/grid_tools.h>

#include <impm/grid/cell_table.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <map>

namespace impm
{
  namespace
  {
    /**
     * The active cells at each vertex of a triangulation, with the cells
     * at a hanging vertex of their faces and (3D) edges: what
     * GridTools::vertex_to_cell_map() gives, as active cell indices in one
     * array (its vector of std::set was a tenth of a 3D set-up).
     */
    template <int dim>
    class VertexToCells
    {
    public:
      explicit VertexToCells(const Triangulation<dim> &tria)
      {
        start.assign(tria.n_vertices() + 1, 0);
        visit(tria, [this](const unsigned int v, const unsigned int) {
          ++start[v + 1];
        });
        for (unsigned int v = 0; v < tria.n_vertices(); ++v)
          start[v + 1] += start[v];
        std::vector<unsigned int> next(start.begin(), start.end() - 1);
        entries.resize(start.back());
        visit(tria, [&](const unsigned int v, const unsigned int c) {
          entries[next[v]++] = c;
        });
      }

      /// The cells at vertex @p v (a cell may appear more than once).
      ArrayView<const unsigned int>
      cells(const unsigned int v) const
      {
        return {entries.data() + start[v], start[v + 1] - start[v]};
      }

    private:
      template <typename Emit>
      static void
      visit(const Triangulation<dim> &tria, const Emit &emit)
      {
        for (const auto &cell : tria.active_cell_iterators())
          for (const unsigned int v : cell->vertex_indices())
            emit(cell->vertex_index(v), cell->active_cell_index());
        // The serial check: p::d::Triangulation's own is collective.
        if (!tria.Triangulation<dim>::has_hanging_nodes())
          return;
        for (const auto &cell : tria.active_cell_iterators())
          {
            for (const unsigned int f : cell->face_indices())
              if (!cell->at_boundary(f) && cell->neighbor(f)->is_active())
                for (unsigned int j = 0; j < cell->face(f)->n_vertices(); ++j)
                  emit(cell->face(f)->vertex_index(j),
                       cell->neighbor(f)->active_cell_index());
            if constexpr (dim == 3)
              for (unsigned int l = 0; l < cell->n_lines(); ++l)
                if (cell->line(l)->has_children())
                  emit(cell->line(l)->child(0)->vertex_index(1),
                       cell->active_cell_index());
          }
      }

      std::vector<unsigned int> start, entries;
    };
  } // namespace
  template <int dim>
  CellTable<dim>::~CellTable()
  {
    connection.disconnect();
  }

  template <int dim>
  void
  CellTable<dim>::update(const BackgroundGrid<dim> &grid)
  {
    build(grid.get_triangulation(), &grid);
  }

  template <int dim>
  void
  CellTable<dim>::update(const Triangulation<dim> &tria)
  {
    build(tria, nullptr);
  }

  template <int dim>
  void
  CellTable<dim>::build(const Triangulation<dim>  &tria,
                        const BackgroundGrid<dim> *grid)
  {
    if (grid != solid_grid)
      {
        solid_grid = grid;
        changed    = true;
      }
    if (&tria != triangulation)
      {
        connection.disconnect();
        triangulation = &tria;
        connection    = tria.signals.any_change.connect([this]() {
          changed = true;
        });
        changed       = true;
        const auto *parallel_tria =
          dynamic_cast<const parallel::TriangulationBase<dim> *>(&tria);
        communicator = parallel_tria != nullptr
                         ? parallel_tria->get_communicator()
                         : MPI_COMM_SELF;
      }
    if (!changed)
      return;
    changed = false;
    ++generation;

    const unsigned int n = tria.n_active_cells();
    cells.resize(n);
    centres.assign(n, Point<dim>());
    lower.assign(n, Point<dim>());
    extents.assign(n, {});
    owned.assign(n, 0);
    relevant.assign(n, 0);
    solid.assign(n, 0);
    owned_cells.clear();
    ghost_cells.clear();
    owned_solid_cells.clear();
    face_start.assign(n + 1, 0);
    faces.clear();
    group_cells.clear();
    for (const auto &cell : tria.active_cell_iterators())
      {
        const unsigned int c = cell->active_cell_index();
        cells[c]             = cell;
        if (cell->is_artificial())
          continue;
        if (grid != nullptr && grid->is_solid(cell))
          {
            solid[c] = 1;
            if (cell->is_locally_owned())
              owned_solid_cells.push_back(c);
            continue;
          }
        relevant[c] = 1;
        if (cell->is_locally_owned())
          {
            owned[c] = 1;
            owned_cells.push_back(c);
          }
        else
          ghost_cells.push_back(c);
        // Cartesian cells: vertex 0 is the lower corner.
        lower[c]   = cell->vertex(0);
        centres[c] = cell->center();
        // TriaAccessor::extent_in_direction() (the longest of the cell's
        // edges along d) from the vertices: the edges' other coordinates
        // agree to round-off, far below what their length resolves.
        for (unsigned int d = 0; d < dim; ++d)
          for (unsigned int v = 0; v < (1u << dim); ++v)
            if (((v >> d) & 1) == 0)
              extents[c][d] =
                std::max(extents[c][d],
                         std::abs(cell->vertex(v | (1u << d))[d] -
                                  cell->vertex(v)[d]));
      }
    // A neighbour's extent: the table's own where it has one (deal.II's
    // extent_in_direction() measures edges, 4.5 % of a 3D adaptation);
    // an artificial neighbour of a ghost cell has none.
    const auto extent_of = [&](const auto &neighbor, const unsigned int d) {
      const unsigned int k = neighbor->active_cell_index();
      return relevant[k] ? extents[k][d] : neighbor->extent_in_direction(d);
    };
    faces.reserve(2 * dim * (owned_cells.size() + ghost_cells.size()));
    for (unsigned int c = 0; c < n; ++c)
      {
        face_start[c] = faces.size();
        if (!relevant[c])
          continue;
        const auto &cell = cells[c];
        for (unsigned int f = 0; f < 2 * dim; ++f)
          {
            const unsigned int d    = f / 2;
            double             area = 1;
            for (unsigned int e = 0; e < dim; ++e)
              if (e != d)
                area *= extents[c][e];
            // A face of the box (the forest's boundary or a solid cell
            // beyond the box) or of the obstacle (boundary id 2 dim).
            if (cell->at_boundary(f) ||
                (grid != nullptr && grid->is_solid(cell->neighbor(f))))
              {
                const bool obstacle =
                  !cell->at_boundary(f) && grid->is_obstacle(cell->neighbor(f));
                faces.push_back(
                  {-1,
                   static_cast<unsigned char>(d),
                   static_cast<unsigned char>(f % 2),
                   static_cast<unsigned char>(obstacle ? 2 * dim : f),
                   3,
                   area,
                   extents[c][d]});
                continue;
              }
            if constexpr (dim > 1)
              if (cell->neighbor(f)->has_children())
                {
                  // Finer neighbours behind a hanging face: one entry per
                  // subface, all sharing the group of the fine cells.
                  const unsigned int group_begin = group_cells.size();
                  for (unsigned int s = 0; s < cell->face(f)->n_children(); ++s)
                    group_cells.push_back(cell->neighbor_child_on_subface(f, s)
                                            ->active_cell_index());
                  const unsigned int group_end = group_cells.size();
                  for (unsigned int s = 0; s < cell->face(f)->n_children(); ++s)
                    {
                      const auto child = cell->neighbor_child_on_subface(f, s);
                      const unsigned int k        = child->active_cell_index();
                      double             sub_area = 1;
                      for (unsigned int e = 0; e < dim; ++e)
                        if (e != d)
                          sub_area *= extent_of(child, e);
                      faces.push_back(
                        {static_cast<int>(k),
                         static_cast<unsigned char>(d),
                         static_cast<unsigned char>(f % 2),
                         0,
                         2,
                         sub_area,
                         0.5 * (extents[c][d] + extent_of(child, d)),
                         group_begin,
                         group_end});
                    }
                  continue;
                }
            auto neighbor = cell->neighbor(f);
            while (neighbor->has_children()) // 1D: the adjacent child
              neighbor = neighbor->child(f == 0 ? 1 : 0);
            const unsigned int k           = neighbor->active_cell_index();
            unsigned int       group_begin = 0, group_end = 0;
            if constexpr (dim > 1)
              if (neighbor->level() < cell->level())
                {
                  // This cell's siblings on the parent's face f.
                  group_begin       = group_cells.size();
                  const auto parent = cell->parent();
                  for (unsigned int s = 0;
                       s < GeometryInfo<dim>::max_children_per_face;
                       ++s)
                    group_cells.push_back(
                      parent
                        ->child(GeometryInfo<dim>::child_cell_on_face(
                          RefinementCase<dim>::isotropic_refinement,
                          f,
                          s))
                        ->active_cell_index());
                  group_end = group_cells.size();
                }
            faces.push_back(
              {static_cast<int>(k),
               static_cast<unsigned char>(d),
               static_cast<unsigned char>(f % 2),
               0,
               static_cast<unsigned char>(
                 neighbor->level() < cell->level() ? 1 : 0),
               area, // a coarser neighbour: this cell's face is the subface
               0.5 * (extents[c][d] + extent_of(neighbor, d)),
               group_begin,
               group_end});
          }
      }
    face_start[n] = faces.size();

    // Cells sharing a vertex: a box cell's box neighbours, a solid cell's
    // box cells.
    const VertexToCells vertex_to_cells(tria);
    vertex_neighbor_start.assign(n + 1, 0);
    vertex_neighbors.clear();
    contact_start.assign(n + 1, 0);
    contacts.clear();
    std::vector<unsigned int> list;
    for (unsigned int c = 0; c < n; ++c)
      {
        vertex_neighbor_start[c] = vertex_neighbors.size();
        contact_start[c]         = contacts.size();
        if (!relevant[c] && !solid[c])
          continue;
        list.clear();
        list.push_back(c);
        for (const unsigned int v : cells[c]->vertex_indices())
          for (const unsigned int other :
               vertex_to_cells.cells(cells[c]->vertex_index(v)))
            if (relevant[other])
              list.push_back(other);
        std::sort(list.begin() + 1, list.end());
        list.erase(std::unique(list.begin() + 1, list.end()), list.end());
        list.erase(std::remove(list.begin() + 1, list.end(), c), list.end());
        if (solid[c])
          contacts.insert(contacts.end(), list.begin() + 1, list.end());
        else
          vertex_neighbors.insert(vertex_neighbors.end(),
                                  list.begin(),
                                  list.end());
      }
    vertex_neighbor_start[n] = vertex_neighbors.size();
    contact_start[n]         = contacts.size();
  }

  template <int dim>
  int
  CellTable<dim>::find_near(const unsigned int c, const Point<dim> &p) const
  {
    for (auto k = vertex_neighbors_begin(c); k != vertex_neighbors_end(c); ++k)
      if (contains(*k, p))
        return static_cast<int>(*k);
    return -1;
  }

  template <int dim>
  void
  CellTable<dim>::update_ghost_exchange() const
  {
    GhostExchange &x = ghost_exchange;
    if (x.generation == generation)
      return;
    x = GhostExchange();
    x.generation = generation;
    // Each ghost learns its owner's index once (deal.II's exchange), and
    // tells the owner which cells to send, in that order. All ghost cells,
    // solid ones too, as deal.II's exchange does.
    const unsigned int n = n_cells();
    std::vector<int>   owner_index(n, -1);
    for (unsigned int c = 0; c < n; ++c)
      if (cells[c]->is_locally_owned())
        owner_index[c] = c;
    using cell_iterator = typename Triangulation<dim>::active_cell_iterator;
    GridTools::exchange_cell_data_to_ghosts<int, Triangulation<dim>>(
      *triangulation,
      [&](const cell_iterator &cell) {
        return std_cxx17::optional<int>(owner_index[cell->active_cell_index()]);
      },
      [&](const cell_iterator &cell, const int &value) {
        owner_index[cell->active_cell_index()] = value;
      });
    std::map<unsigned int, std::vector<unsigned int>> wanted, ghosts;
    for (unsigned int c = 0; c < n; ++c)
      if (cells[c]->is_ghost())
        {
          const unsigned int owner = cells[c]->subdomain_id();
          wanted[owner].push_back(owner_index[c]);
          ghosts[owner].push_back(c);
        }
    for (auto &[rank, asked] : Utilities::MPI::some_to_some(communicator, wanted))
      {
        x.send_ranks.push_back(rank);
        x.send_cells.push_back(std::move(asked));
      }
    for (auto &[rank, mine] : ghosts)
      {
        x.receive_ranks.push_back(rank);
        x.receive_cells.push_back(std::move(mine));
      }
    x.send_buffers.resize(x.send_cells.size());
    x.receive_buffers.resize(x.receive_cells.size());
    x.requests.resize(x.send_cells.size() + x.receive_cells.size());
  }

  template <int dim>
  template <typename T>
  void
  CellTable<dim>::exchange_to_ghosts(std::vector<T>    &data,
                                     const unsigned int block) const
  {
    if (Utilities::MPI::n_mpi_processes(communicator) == 1)
      return;
    update_ghost_exchange();
    GhostExchange &x = ghost_exchange;
    // A tag of its own; the messages of one call are all received before
    // it returns, so consecutive calls cannot mix.
    constexpr int     tag   = 4271;
    const std::size_t bytes = block * sizeof(T);
    for (unsigned int i = 0; i < x.receive_ranks.size(); ++i)
      {
        x.receive_buffers[i].resize(bytes * x.receive_cells[i].size());
        const int ierr = MPI_Irecv(x.receive_buffers[i].data(),
                                   x.receive_buffers[i].size(),
                                   MPI_BYTE,
                                   x.receive_ranks[i],
                                   tag,
                                   communicator,
                                   &x.requests[i]);
        AssertThrowMPI(ierr);
      }
    for (unsigned int i = 0; i < x.send_ranks.size(); ++i)
      {
        x.send_buffers[i].resize(bytes * x.send_cells[i].size());
        char *buffer = x.send_buffers[i].data();
        for (const unsigned int c : x.send_cells[i])
          {
            std::memcpy(buffer, &data[block * c], bytes);
            buffer += bytes;
          }
        const int ierr = MPI_Isend(x.send_buffers[i].data(),
                                   x.send_buffers[i].size(),
                                   MPI_BYTE,
                                   x.send_ranks[i],
                                   tag,
                                   communicator,
                                   &x.requests[x.receive_ranks.size() + i]);
        AssertThrowMPI(ierr);
      }
    const int ierr =
      MPI_Waitall(x.requests.size(), x.requests.data(), MPI_STATUSES_IGNORE);
    AssertThrowMPI(ierr);
    for (unsigned int i = 0; i < x.receive_ranks.size(); ++i)
      {
        const char *buffer = x.receive_buffers[i].data();
        for (const unsigned int c : x.receive_cells[i])
          {
            std::memcpy(&data[block * c], buffer, bytes);
            buffer += bytes;
          }
      }
  }

  template <int dim>
  void
  CellTable<dim>::exchange_bytes_to_ghosts(
    const std::function<void(unsigned int, std::vector<char> &)> &pack,
    std::vector<std::size_t>                                     &start,
    std::vector<char>                                            &received) const
  {
    const unsigned int n = n_cells();
    start.assign(n + 1, 0);
    received.clear();
    if (Utilities::MPI::n_mpi_processes(communicator) == 1)
      return;
    update_ghost_exchange();
    GhostExchange &x = ghost_exchange;
    // A message per neighbouring rank: the byte count of each of its cells
    // (in the order it asked for them), then their bytes.
    constexpr int tag = 4272;
    using Count       = std::uint64_t;
    for (unsigned int i = 0; i < x.send_ranks.size(); ++i)
      {
        std::vector<char> &buffer = x.send_buffers[i];
        const std::size_t  header = sizeof(Count) * x.send_cells[i].size();
        buffer.assign(header, 0);
        for (unsigned int j = 0; j < x.send_cells[i].size(); ++j)
          {
            const std::size_t before = buffer.size();
            pack(x.send_cells[i][j], buffer);
            const Count count = buffer.size() - before;
            std::memcpy(buffer.data() + sizeof(Count) * j, &count, sizeof(Count));
          }
        const int ierr = MPI_Isend(buffer.data(),
                                   buffer.size(),
                                   MPI_BYTE,
                                   x.send_ranks[i],
                                   tag,
                                   communicator,
                                   &x.requests[i]);
        AssertThrowMPI(ierr);
      }
    for (unsigned int i = 0; i < x.receive_ranks.size(); ++i)
      {
        MPI_Status status;
        int        ierr = MPI_Probe(x.receive_ranks[i], tag, communicator, &status);
        AssertThrowMPI(ierr);
        int size = 0;
        ierr     = MPI_Get_count(&status, MPI_BYTE, &size);
        AssertThrowMPI(ierr);
        x.receive_buffers[i].resize(size);
        ierr = MPI_Recv(x.receive_buffers[i].data(),
                        size,
                        MPI_BYTE,
                        x.receive_ranks[i],
                        tag,
                        communicator,
                        MPI_STATUS_IGNORE);
        AssertThrowMPI(ierr);
        for (unsigned int j = 0; j < x.receive_cells[i].size(); ++j)
          {
            Count count;
            std::memcpy(&count,
                        x.receive_buffers[i].data() + sizeof(Count) * j,
                        sizeof(Count));
            start[x.receive_cells[i][j] + 1] = count;
          }
      }
    for (unsigned int c = 0; c < n; ++c)
      start[c + 1] += start[c];
    received.resize(start[n]);
    for (unsigned int i = 0; i < x.receive_ranks.size(); ++i)
      {
        const char *payload = x.receive_buffers[i].data() +
                              sizeof(Count) * x.receive_cells[i].size();
        for (const unsigned int k : x.receive_cells[i])
          {
            const std::size_t count = start[k + 1] - start[k];
            if (count > 0)
              std::memcpy(received.data() + start[k], payload, count);
            payload += count;
          }
      }
    const int ierr =
      MPI_Waitall(x.send_ranks.size(), x.requests.data(), MPI_STATUSES_IGNORE);
    AssertThrowMPI(ierr);
  }

  template class CellTable<1>;
  template class CellTable<2>;
  template class CellTable<3>;
  template void
  CellTable<1>::exchange_to_ghosts(std::vector<double> &,
                                    const unsigned int) const;
  template void
  CellTable<2>::exchange_to_ghosts(std::vector<double> &,
                                    const unsigned int) const;
  template void
  CellTable<3>::exchange_to_ghosts(std::vector<double> &,
                                    const unsigned int) const;
  template void
  CellTable<1>::exchange_to_ghosts(std::vector<int> &,
                                    const unsigned int) const;
  template void
  CellTable<2>::exchange_to_ghosts(std::vector<int> &,
                                    const unsigned int) const;
  template void
  CellTable<3>::exchange_to_ghosts(std::vector<int> &,
                                    const unsigned int) const;
  template void
  CellTable<1>::exchange_to_ghosts(std::vector<unsigned char> &,
                                    const unsigned int) const;
  template void
  CellTable<2>::exchange_to_ghosts(std::vector<unsigned char> &,
                                    const unsigned int) const;
  template void
  CellTable<3>::exchange_to_ghosts(std::vector<unsigned char> &,
                                    const unsigned int) const;
} // namespace impm
