#include <deal.II/base/mpi.h>

#include <deal.II/distributed/tria_base.h>
#include <deal.II/grid/grid_tools.h>

#include <impm/critical_time_step/critical_time_step.h>
#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>

#include <boost/serialization/array.hpp>
#include <cmath>
#include <limits>

namespace impm
{
  namespace
  {
    // The neighbour across face f when it is an active cell of the same
    // size, so that the pair formulas apply; an invalid iterator otherwise.
    template <int dim>
    typename Triangulation<dim>::active_cell_iterator
    pair_neighbor(const typename Triangulation<dim>::active_cell_iterator &cell,
                  const unsigned int                                       f)
    {
      if (cell->at_boundary(f))
        return {};
      const auto neighbor = cell->neighbor(f);
      if (neighbor->has_children() || neighbor->level() != cell->level())
        return {};
      return neighbor;
    }

    // Copies per-cell data of the locally owned cells to the ghost cells
    // of the other ranks (no-op on a serial triangulation).
    template <int dim, typename T>
    void
    exchange_to_ghosts(const Triangulation<dim> &tria, std::vector<T> &data)
    {
      if (dynamic_cast<const parallel::TriangulationBase<dim> *>(&tria) ==
          nullptr)
        return;
      using Iterator = typename Triangulation<dim>::active_cell_iterator;
      GridTools::exchange_cell_data_to_ghosts<T, Triangulation<dim>>(
        tria,
        [&](const Iterator &cell) -> std_cxx17::optional<T> {
          return data[cell->active_cell_index()];
        },
        [&](const Iterator &cell, const T &value) {
          data[cell->active_cell_index()] = value;
        });
    }
  } // namespace

  namespace
  {
    constexpr StressUpdateScheme all_stress_update_schemes[] = {
      StressUpdateScheme::USF,
      StressUpdateScheme::USL,
      StressUpdateScheme::MUSL,
      StressUpdateScheme::moving_mesh};
  }

  std::string
  stress_update_scheme_name(const StressUpdateScheme scheme)
  {
    switch (scheme)
      {
        case StressUpdateScheme::USF:
          return "USF";
        case StressUpdateScheme::USL:
          return "USL";
        case StressUpdateScheme::MUSL:
          return "MUSL";
        case StressUpdateScheme::moving_mesh:
          return "moving mesh";
      }
    return "?";
  }

  template <int dim>
  void
  CriticalTimeStep<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Time stepping");
    prm.declare_entry(
      "Scheme",
      "USL",
      Patterns::Selection("USF|USL|MUSL|moving mesh"),
      "Explicit MPM scheme (seed 2 section 2): when the particle stress is "
      "updated. USF: first, from the P2G grid velocity; USL: last, from the "
      "updated grid velocity; MUSL: last, from the grid velocity of the "
      "remapped updated particle momentum (more stable, seed 2 section "
      "4.2); moving mesh: fully Lagrangian, the grid moves with the points "
      "and they keep their cells (section 2.2, the verification mode: a FEM "
      "with the points as quadrature points; USL's stress update). Not "
      "set: USL with Method = explicit (seed 2's scheme), MUSL with "
      "Method = WCMPM (USL is unstable for the weakly compressible fluid, "
      "doc/incompressible_mpm.md); iMPM does not use it.",
      // has_to_be_set: ParameterHandler then records whether the input
      // gave it, for the default per method (parse_parameters).
      true);
    prm.declare_entry(
      "Critical time step formula",
      "original",
      Patterns::Selection("original|one cell|two cell"),
      "original: h / c over the cells holding material (seed 2 eq. 45), c "
      "the largest sound speed sqrt(M / rho_p) of a cell's points, M the "
      "wave modulus (E in 1D, lambda + 2 mu in 2D/3D). one cell: alpha h / c "
      "per cell with the cell's own nodal masses (eq. 75, a USL bound). two "
      "cell: alpha h / c over every pair of neighbouring cells with material, "
      "per direction (eq. 46 for USL with fully reconstructed nodal masses, "
      "eq. 60-61 for MUSL and USF with partly reconstructed ones, eq. 78 in "
      "2D/3D): safe at CFL ~0.7 (USL) and ~1 (MUSL).");
    prm.declare_entry(
      "Sound speed modification",
      "false",
      Patterns::Bool(),
      "Replace M by M + sigma_p (the point's normal stress in the "
      "direction, tension positive) in every formula: the geometric "
      "stiffness of seed 2 section 4.3, eq. 72-73.");
    prm.declare_entry("CFL number",
                      "0.5",
                      Patterns::Double(0),
                      "The time step is CFL number x critical time step; > 0.");
    prm.declare_entry("Maximum time step",
                      "1e30",
                      Patterns::Double(0),
                      "Upper bound of the adaptive time step (s), > 0.");
    prm.declare_entry(
      "Fixed time step",
      "0",
      Patterns::Double(0),
      "A constant time step (s); 0 means adaptive (CFL x critical).");
    prm.declare_entry(
      "Mass damping",
      "0",
      Patterns::Double(0),
      "Method = explicit: the mass-proportional damping coefficient c (1/s) "
      "of the grid update, m dv/dt = f - c m v, backward Euler in the "
      "damping (stable for every c dt): a dynamic relaxation that brings a "
      "solid to its static state without changing it (Turek & Hron's CSM1, "
      "doc/solids_and_fsi.md). A free body's velocity decays as exp(-c t); "
      "c = 2 omega damps a mode of angular frequency omega critically. 0: "
      "no damping.");
    prm.leave_subsection();
  }

  template <int dim>
  void
  CriticalTimeStep<dim>::parse_parameters(ParameterHandler &prm)
  {
    const bool weakly_compressible = prm.get("Method") == "WCMPM";
    prm.enter_subsection("Time stepping");
    for (const StressUpdateScheme s : all_stress_update_schemes)
      if (stress_update_scheme_name(s) == prm.get("Scheme"))
        scheme = s;
    if (weakly_compressible && !entry_was_set(prm, "Time stepping/Scheme"))
      scheme = StressUpdateScheme::MUSL;
    const std::string name   = prm.get("Critical time step formula");
    formula                  = name == "original"
                                 ? CriticalTimeStepFormula::original
                                 : (name == "one cell" ? CriticalTimeStepFormula::one_cell
                                                       : CriticalTimeStepFormula::two_cell);
    sound_speed_modification = prm.get_bool("Sound speed modification");
    cfl_number               = prm.get_double("CFL number");
    maximum_time_step        = prm.get_double("Maximum time step");
    fixed_time_step          = prm.get_double("Fixed time step");
    mass_damping             = prm.get_double("Mass damping");
    prm.leave_subsection();
    require_positive("Time stepping/CFL number", cfl_number);
    require_positive("Time stepping/Maximum time step", maximum_time_step);
  }

  template <int dim>
  double
  CriticalTimeStep<dim>::critical_time_step(
    const BackgroundGrid<dim>                        &grid,
    const MaterialPoints<dim>                        &points,
    const Bodies<dim>                                &bodies,
    const LinearAlgebra::distributed::Vector<double> *mesh_displacement,
    const bool                                        use_collected_sums) const
  {
    const bool musl =
      scheme == StressUpdateScheme::MUSL || scheme == StressUpdateScheme::USF;
    return critical_time_step(grid,
                              points,
                              bodies,
                              formula,
                              musl,
                              !musl,
                              mesh_displacement,
                              use_collected_sums);
  }

  template <int dim>
  double
  CriticalTimeStep<dim>::critical_time_step(
    const BackgroundGrid<dim>                        &grid,
    const MaterialPoints<dim>                        &points,
    const Bodies<dim>                                &bodies,
    const CriticalTimeStepFormula                     formula,
    const bool                                        musl,
    const bool                                        fully_reconstructed,
    const LinearAlgebra::distributed::Vector<double> *mesh_displacement,
    const bool                                        use_collected_sums) const
  {
    using namespace CriticalTimeStepFormulas;
    using Props          = ParticleProperties<dim>;
    const auto &tria     = grid.get_triangulation();
    double      dt       = std::numeric_limits<double>::infinity();
    const auto  h_over_c = [](const double h, const double c2) {
      return c2 > 0 ? h / std::sqrt(c2)
                     : std::numeric_limits<double>::infinity();
    };

    // The cell's extent in direction d; in a moving mesh the shortest of
    // its moved edges along d.
    std::vector<types::global_dof_index> dofs(grid.fe.n_dofs_per_cell());
    update_cell_table(tria);
    const auto extent = [&](const unsigned int index, const unsigned int d) {
      if (mesh_displacement == nullptr)
        return cell_extents[index][d];
      const auto &cell = cells[index];
      grid.dof_cell(cell)->get_dof_indices(dofs);
      double shortest = std::numeric_limits<double>::infinity();
      for (unsigned int v = 0; v < GeometryInfo<dim>::vertices_per_cell; ++v)
        if (((v >> d) & 1) == 0)
          {
            const unsigned int w    = v | (1u << d);
            Tensor<1, dim>     edge = cell->vertex(w) - cell->vertex(v);
            for (unsigned int c = 0; c < dim; ++c)
              edge[c] += (*mesh_displacement)(dofs[grid.local_dof[w][c]]) -
                         (*mesh_displacement)(dofs[grid.local_dof[v][c]]);
            shortest = std::min(shortest, edge.norm());
          }
      return shortest;
    };

    // The directional moments of every locally owned cell (eq. 78): from
    // the sums the step's first P2G pass collected, or collected here.
    if (!use_collected_sums)
      {
        begin_sums(tria, bodies, formula);
        for (const auto &cell : tria.active_cell_iterators())
          {
            if (!cell->is_locally_owned() ||
                points.handler.n_particles_in_cell(cell) == 0)
              continue;
            for (const auto &particle : points.handler.particles_in_cell(cell))
              {
                const auto props = particle.get_properties();
                add_point(cell->active_cell_index(),
                          particle.get_reference_location(),
                          props.data());
              }
          }
      }
    for (const unsigned int cell : touched) // the cells holding points
      {
        const Moments &m = moments[cell];
        if (formula == CriticalTimeStepFormula::original)
          for (unsigned int d = 0; d < dim; ++d)
            dt = std::min(dt,
                          h_over_c(extent(cell, d),
                                   m[d].max_sound_speed_squared)); // eq. 45
        else if (formula == CriticalTimeStepFormula::one_cell)
          for (unsigned int d = 0; d < dim; ++d)
            dt = std::min(dt,
                          alpha_one_cell(m[d], m[d].lower, m[d].upper) *
                            h_over_c(extent(cell, d),
                                     m[d].max_sound_speed_squared)); // eq. 75
      }

    if (formula == CriticalTimeStepFormula::two_cell)
      {
        exchange_to_ghosts(tria, moments);
        const Moments empty{};
        const auto    moments_of = [&](const int index) -> const Moments    &{
          return index >= 0 ? moments[index] : empty;
        };

        // Fully reconstructed directional masses of each cell's lower and
        // upper face: the cell's share plus its neighbour's.
        if (fully_reconstructed)
          {
            face_masses.assign(tria.n_active_cells(), {});
            for (unsigned int cell = 0; cell < cells.size(); ++cell)
              if (owned[cell])
                for (unsigned int d = 0; d < dim; ++d)
                  {
                    const auto &own   = moments[cell][d];
                    auto       &faces = face_masses[cell][d];
                    const auto &near  = neighbors[cell];
                    faces[0] = own.lower + moments_of(near[2 * d])[d].upper;
                    faces[1] = own.upper + moments_of(near[2 * d + 1])[d].lower;
                  }
            exchange_to_ghosts(tria, face_masses);
          }

        // Every pair (lower, upper) along direction d that has a locally
        // owned cell with material; a missing neighbour is a massless cell.
        for (const unsigned int cell : touched)
          {
            for (unsigned int d = 0; d < dim; ++d)
              for (unsigned int side = 0; side < 2; ++side)
                {
                  const int          neighbor = neighbors[cell][2 * d + side];
                  const bool         has_neighbor = neighbor >= 0;
                  const CellMoments &own          = moments[cell][d];
                  const CellMoments &other        = moments_of(neighbor)[d];
                  const CellMoments &c1           = side == 0 ? other : own;
                  const CellMoments &c2           = side == 0 ? own : other;

                  PairNodalMasses masses = partly_reconstructed(c1, c2);
                  if (fully_reconstructed)
                    {
                      const auto &faces = face_masses[cell][d];
                      if (side == 0)
                        masses = {has_neighbor ? face_masses[neighbor][d][0]
                                               : 0.,
                                  faces[0],
                                  faces[1]};
                      else
                        masses = {faces[0],
                                  faces[1],
                                  has_neighbor ? face_masses[neighbor][d][1]
                                               : 0.};
                    }
                  // A single point in the pair: MUSL's remapped field of one
                  // point is rigid (eq. 77, K_eq = 0), and what stiffness a
                  // fixed node gives it has the exact ratio 2 for any xi
                  // (tests/stability_single_point.prm): use that instead of
                  // eq. 60-61's round-off.
                  const double alpha =
                    !musl ? alpha_two_cell_usl(c1, c2, masses)
                          : (c1.n_points + c2.n_points == 1
                               ? 2.
                               : alpha_two_cell_musl(c1, c2, masses));
                  const double c2max = std::max(c1.max_sound_speed_squared,
                                                c2.max_sound_speed_squared);
                  dt = std::min(dt, alpha * h_over_c(extent(cell, d), c2max));
                }
          }
      }
    return Utilities::MPI::min(dt, grid.communicator);
  }

  template <int dim>
  void
  CriticalTimeStep<dim>::begin_sums(const Triangulation<dim>     &tria,
                                    const Bodies<dim>            &bodies,
                                    const CriticalTimeStepFormula formula) const
  {
    update_cell_table(tria);
    // Clear only what the last sums touched (the ghost entries are
    // overwritten by every exchange).
    for (const unsigned int cell : touched)
      {
        moments[cell]    = Moments();
        is_touched[cell] = 0;
      }
    touched.clear();
    sums_bodies.clear();
    for (unsigned int k = 0; k < bodies.size(); ++k)
      sums_bodies.push_back(
        {bodies[k].wave_modulus(),
         dynamic_cast<const Hyperelastic<dim> *>(&bodies[k])});
    sums_full_moments = formula != CriticalTimeStepFormula::original;
  }

  template <int dim>
  void
  CriticalTimeStep<dim>::update_cell_table(const Triangulation<dim> &tria) const
  {
    if (&tria != table_triangulation)
      {
        table_connection.disconnect();
        table_triangulation = &tria;
        table_connection    = tria.signals.any_change.connect([this]() {
          table_changed = true;
        });
        table_changed       = true;
      }
    if (!table_changed)
      return;
    table_changed        = false;
    const unsigned int n = tria.n_active_cells();
    cells.resize(n);
    cell_extents.resize(n);
    owned.assign(n, 0);
    neighbors.assign(n, {});
    moments.assign(n, Moments());
    is_touched.assign(n, 0);
    touched.clear();
    for (const auto &cell : tria.active_cell_iterators())
      {
        const unsigned int index = cell->active_cell_index();
        cells[index]             = cell;
        owned[index]             = cell->is_locally_owned();
        if (cell->is_artificial())
          continue;
        for (unsigned int d = 0; d < dim; ++d)
          cell_extents[index][d] = cell->extent_in_direction(d);
        for (unsigned int f = 0; f < 2 * dim; ++f)
          {
            const auto neighbor = pair_neighbor<dim>(cell, f);
            neighbors[index][f] =
              neighbor.state() == IteratorState::valid
                ? static_cast<int>(neighbor->active_cell_index())
                : -1;
          }
      }
  }

  template <int dim>
  double
  CriticalTimeStep<dim>::time_step(
    const BackgroundGrid<dim>                        &grid,
    const MaterialPoints<dim>                        &points,
    const Bodies<dim>                                &bodies,
    const LinearAlgebra::distributed::Vector<double> *mesh_displacement,
    const bool                                        use_collected_sums) const
  {
    if (fixed_time_step > 0)
      return fixed_time_step;
    return std::min(maximum_time_step,
                    cfl_number * critical_time_step(grid,
                                                    points,
                                                    bodies,
                                                    mesh_displacement,
                                                    use_collected_sums));
  }

  template class CriticalTimeStep<1>;
  template class CriticalTimeStep<2>;
  template class CriticalTimeStep<3>;
} // namespace impm
