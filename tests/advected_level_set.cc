// AdvectedLevelSet: the level set equation (seed 1 eq. 35, WENO3 + RK3-TVD)
// and the reinitialisation (eq. 36, forward Euler with the subcell fix of
// Russo & Smereka 2000). Areas and volumes are integrals of 1 - H(phi) with
// the smoothed Heaviside of half-width 1.5 h; the zero-set error is the
// area between the zero sets (integral of |H(phi) - H(phi_ref)|) divided by
// the surface length, i.e. the mean displacement of the surface, in cells.
// The bounds are what the method meets here with some margin, stated so
// that a regression shows; the rigid motions need no reinitialisation, so
// every call only adds error and the runs with it measure that cost.
//
// Independent references of the checks:
// 1. 1D translation of phi = tanh((x - 0.3) / 0.1) by v = 1 over t = 0.25,
//    against the exact phi(x - t) (away from the inflow boundary): the L1
//    error converges at order > 2 (WENO3 is third order where smooth, less
//    at the inflection point, where its weights leave the linear ones).
// 2. A circle (radius 0.15 at (0.5, 0.75)) in the rigid rotation
//    v = 2 pi (0.5 - y, x - 0.5) of the unit square on 128^2 cells, one
//    revolution in steps of one sub-step (CFL 0.5), reinitialised (2
//    iterations) every 5 steps and every step: after one turn the exact
//    solution is the initial circle, so its area (pi r^2, also checked at
//    the start) and its zero set are the reference. Every step, the O(h^2)
//    drift of each call of the first-order fix adds up to about a cell
//    (area +10%; 3% at 256^2, 24% at 64^2): the bound of that run is a
//    regression bound on the drift, not an accuracy claim.
// 3. Zalesak's slotted disk (the same disk, slot 0.05 wide and 0.25 deep)
//    in the same rotation, reinitialised every 5 steps: the exact area
//    (disk minus the slot's part of it, by quadrature) and the initial zero
//    set. Without reinitialisation the area grows by 8.8% (the slot's
//    corners fill in).
// 4. Reinitialisation of phi0 = (|x - c| - R) (0.5 + x^2 + y^2) by 30
//    iterations: the zero set is the circle and the exact result is its
//    signed distance, so |grad phi| = 1 in a band of 3 cells around the
//    circle (central differences) and the zero crossings along the grid
//    lines, linearly interpolated, lie on the exact circle (phi0's own
//    crossings, printed too, are off by their interpolation error).
// 5. A sphere (radius 0.2) translated by (0.3, 0.3, 0.3) on 32^3 cells in
//    60 steps, not reinitialised and reinitialised every 5 steps: the
//    volume of the exact translated sphere (by the same integral, 2% above
//    4/3 pi r^3 at 6.4 cells per radius), the exact centroid displacement
//    and the translated sphere's zero set.
// 6. A grid with a refined half is rejected with an InputError naming the
//    parameter.
// Every value of phi is computed by the owner of its cell from the same
// values on any partition; the two-rank output equals the one-rank one,
// including the 10-digit checksums of phi (also on three ranks, by hand).
#include <deal.II/distributed/tria.h>
#include <deal.II/grid/grid_generator.h>

#include <impm/free_surface/advected_level_set.h>
#include <impm/grid/cell_table.h>
#include <impm/core/exceptions.h>

#include <cmath>
#include <functional>

#include "tests.h"

namespace
{
  /// The smoothed Heaviside of half-width @p eps.
  double
  heaviside(const double phi, const double eps)
  {
    if (phi < -eps)
      return 0;
    if (phi > eps)
      return 1;
    return 0.5 *
           (1 + phi / eps + std::sin(numbers::PI * phi / eps) / numbers::PI);
  }

  /// The volume of {phi < 0} by the smoothed Heaviside.
  template <int dim>
  double
  inside(const impm::CellTable<dim> &table, const std::vector<double> &phi)
  {
    double sum = 0;
    for (const unsigned int c : table.owned_cells)
      {
        double V = 1;
        for (unsigned int d = 0; d < dim; ++d)
          V *= table.extents[c][d];
        sum += (1 - heaviside(phi[c], 1.5 * table.extents[c][0])) * V;
      }
    return Utilities::MPI::sum(sum, MPI_COMM_WORLD);
  }

  /// The volume between the zero sets of @p phi and @p reference.
  template <int dim>
  double
  between(const impm::CellTable<dim> &table,
          const std::vector<double>  &phi,
          const std::vector<double>  &reference)
  {
    double sum = 0;
    for (const unsigned int c : table.owned_cells)
      {
        double V = 1;
        for (unsigned int d = 0; d < dim; ++d)
          V *= table.extents[c][d];
        const double eps = 1.5 * table.extents[c][0];
        sum +=
          std::abs(heaviside(phi[c], eps) - heaviside(reference[c], eps)) * V;
      }
    return Utilities::MPI::sum(sum, MPI_COMM_WORLD);
  }

  /// The integral of phi^2 to 10 digits: phi is computed from the same
  /// values whatever the partition, so this must not change with the number
  /// of ranks (beyond the round-off of the sum).
  template <int dim>
  void
  print_checksum(const impm::CellTable<dim> &table,
                 const std::vector<double>  &phi)
  {
    double sum = 0;
    for (const unsigned int c : table.owned_cells)
      {
        double V = 1;
        for (unsigned int d = 0; d < dim; ++d)
          V *= table.extents[c][d];
        sum += phi[c] * phi[c] * V;
      }
    deallog << "  checksum (integral of phi^2): " << std::setprecision(10)
            << Utilities::MPI::sum(sum, MPI_COMM_WORLD) << std::setprecision(3)
            << std::endl;
  }

  double
  segment_distance(const Point<2> &p, const Point<2> &a, const Point<2> &b)
  {
    const Tensor<1, 2> ab = b - a;
    const double       t =
      std::max(0., std::min(1., (p - a) * ab / ab.norm_square()));
    return (p - (a + t * ab)).norm();
  }

  // Zalesak's disk: centre (0.5, 0.75), radius 0.15, the slot
  // |x - 0.5| < 0.025, y < 0.85 cut from the bottom.
  const Point<2> disk_centre(0.5, 0.75);
  const double   disk_radius = 0.15, slot_half_width = 0.025, slot_top = 0.85;
  const double   slot_bottom =
    0.75 -
    std::sqrt(disk_radius * disk_radius - slot_half_width * slot_half_width);

  /// The exact signed distance to the slotted disk, negative inside.
  double
  zalesak(const Point<2> &p)
  {
    const Point<2> bottom_left(0.5 - slot_half_width, slot_bottom),
      top_left(0.5 - slot_half_width, slot_top),
      top_right(0.5 + slot_half_width, slot_top),
      bottom_right(0.5 + slot_half_width, slot_bottom);
    double d = std::min({segment_distance(p, bottom_left, top_left),
                         segment_distance(p, top_left, top_right),
                         segment_distance(p, top_right, bottom_right)});
    // The arc: all of the circle but the slot's opening at the bottom.
    const Tensor<1, 2> r = p - disk_centre;
    if (r[1] > 0 || std::abs(r[0]) * disk_radius >= slot_half_width * r.norm())
      d = std::min(d, std::abs(r.norm() - disk_radius));
    else
      d =
        std::min(d,
                 std::min((p - bottom_left).norm(), (p - bottom_right).norm()));
    const bool in_slot =
      std::abs(p[0] - 0.5) < slot_half_width && p[1] < slot_top;
    return r.norm() < disk_radius && !in_slot ? -d : d;
  }

  /// The exact area of the slotted disk: pi r^2 minus the integral over
  /// the slot's width of (slot_top - lower circle), by Simpson's rule.
  double
  zalesak_area()
  {
    const unsigned int n   = 2000;
    const double       h   = 2 * slot_half_width / n;
    double             sum = 0;
    for (unsigned int i = 0; i <= n; ++i)
      {
        const double s = -slot_half_width + i * h;
        const double f =
          slot_top - (0.75 - std::sqrt(disk_radius * disk_radius - s * s));
        sum += f * (i == 0 || i == n ? 1 : (i % 2 == 1 ? 4 : 2));
      }
    return numbers::PI * disk_radius * disk_radius - sum * h / 3;
  }

  double
  zalesak_perimeter()
  {
    return disk_radius *
             (2 * numbers::PI - 2 * std::asin(slot_half_width / disk_radius)) +
           2 * (slot_top - slot_bottom) + 2 * slot_half_width;
  }

  // 1. 1D translation: the L1 error over x in [0.4, 0.9].
  double
  translation_error_1d(const unsigned int n_refinements)
  {
    Triangulation<1> tria;
    GridGenerator::hyper_cube(tria, 0, 1);
    tria.refine_global(n_refinements);
    impm::CellTable<1> table;
    table.update(tria);
    const auto exact = [](const double x) {
      return std::tanh((x - 0.3) / 0.1);
    };
    std::vector<double>       phi(table.n_cells());
    std::vector<Tensor<1, 1>> velocity(table.n_cells());
    for (unsigned int c = 0; c < table.n_cells(); ++c)
      {
        phi[c]         = exact(table.centres[c][0]);
        velocity[c][0] = 1;
      }
    impm::AdvectedLevelSet<1> level_set;
    const double              t = 0.25;
    level_set.advect(table, velocity, t, phi);
    double error = 0;
    for (unsigned int c = 0; c < table.n_cells(); ++c)
      {
        const double x = table.centres[c][0];
        if (x > 0.4 && x < 0.9)
          error += std::abs(phi[c] - exact(x - t)) * table.extents[c][0];
      }
    return error;
  }

  // 2., 3. One revolution of the rigid rotation.
  void
  rotation(const std::string                             &name,
           const std::function<double(const Point<2> &)> &initial,
           const double                                   exact_area,
           const double                                   perimeter,
           const unsigned int                             n_refinements,
           const unsigned int                             interval,
           const double                                   area_bound,
           const double                                   displacement_bound)
  {
    parallel::distributed::Triangulation<2> tria(MPI_COMM_WORLD);
    GridGenerator::hyper_cube(tria, 0, 1);
    tria.refine_global(n_refinements);
    impm::CellTable<2> table;
    table.update(tria);
    impm::AdvectedLevelSet<2>::check_uniform(table);
    const unsigned int        n = table.n_cells();
    const double              h = 1. / (1u << n_refinements);
    std::vector<double>       phi(n), reference(n);
    std::vector<Tensor<1, 2>> velocity(n);
    for (unsigned int c = 0; c < n; ++c)
      if (table.relevant[c])
        {
          const Point<2> &x = table.centres[c];
          phi[c]            = initial(x);
          velocity[c][0]    = 2 * numbers::PI * (0.5 - x[1]);
          velocity[c][1]    = 2 * numbers::PI * (x[0] - 0.5);
        }
    reference = phi;

    // Steps of one sub-step each: sum_d |v_d| / h < 2 pi / h.
    const unsigned int n_steps =
      std::ceil(2 * numbers::PI / (impm::AdvectedLevelSet<2>::cfl * h));
    impm::AdvectedLevelSet<2> level_set;
    for (unsigned int step = 0; step < n_steps; ++step)
      {
        level_set.advect(table, velocity, 1. / n_steps, phi);
        if ((step + 1) % interval == 0)
          level_set.reinitialize(table, phi, 2);
      }

    const double area0        = inside(table, reference);
    const double area         = inside(table, phi);
    const double change       = 100 * (area - area0) / area0;
    const double displacement = between(table, phi, reference) / perimeter / h;
    deallog << name << ", " << (1u << n_refinements) << "^2 cells, " << n_steps
            << " steps, reinitialised every " << interval << std::endl;
    deallog << "  initial area / exact: " << area0 / exact_area << std::endl;
    deallog << "  area change after one revolution: " << change << "%"
            << std::endl;
    deallog << "  mean zero-set displacement: " << displacement << " cells"
            << std::endl;
    print_checksum(table, phi);
    deallog << "  |area change| < " << area_bound
            << "%: " << yes_no(std::abs(change) < area_bound) << std::endl;
    deallog << "  displacement < " << displacement_bound
            << " cells: " << yes_no(displacement < displacement_bound)
            << std::endl;
  }

  // 4. Reinitialisation of a distorted distance.
  void
  reinitialization(const unsigned int n_refinements,
                   const unsigned int n_iterations,
                   const double       gradient_bound,
                   const double       crossing_bound)
  {
    parallel::distributed::Triangulation<2> tria(MPI_COMM_WORLD);
    GridGenerator::hyper_cube(tria, 0, 1);
    tria.refine_global(n_refinements);
    impm::CellTable<2> table;
    table.update(tria);
    const unsigned int  n = table.n_cells();
    const double        h = 1. / (1u << n_refinements);
    const Point<2>      centre(0.5, 0.5);
    const double        R = 0.3;
    std::vector<double> phi(n);
    for (unsigned int c = 0; c < n; ++c)
      if (table.relevant[c])
        {
          const Point<2> &x = table.centres[c];
          phi[c] = ((x - centre).norm() - R) * (0.5 + x.norm_square());
        }

    // The largest | |grad phi| - 1 | (central differences) over the cells
    // within 3 cells of the circle, and the largest distance of the
    // linearly interpolated zero crossings from the circle, in cells.
    const auto measure = [&](const std::vector<double> &f) {
      double gradient = 0, crossing = 0;
      for (const unsigned int c : table.owned_cells)
        {
          const Point<2>    &x = table.centres[c];
          std::array<int, 4> nb;
          nb.fill(-1);
          for (auto face = table.faces_begin(c); face != table.faces_end(c);
               ++face)
            nb[2 * face->direction + face->upper] = face->neighbor;
          if (std::abs((x - centre).norm() - R) < 3 * h &&
              *std::min_element(nb.begin(), nb.end()) >= 0)
            {
              Tensor<1, 2> g;
              for (unsigned int d = 0; d < 2; ++d)
                g[d] = (f[nb[2 * d + 1]] - f[nb[2 * d]]) / (2 * h);
              gradient = std::max(gradient, std::abs(g.norm() - 1));
            }
          for (unsigned int d = 0; d < 2; ++d)
            {
              const int up = nb[2 * d + 1];
              if (up < 0 || f[c] * f[up] >= 0)
                continue;
              // The crossing on the segment from x to the upper centre,
              // and the circle's crossing of that grid line nearest to it.
              const double t  = f[c] / (f[c] - f[up]);
              const double s  = x[d] + t * h;
              const double o  = x[1 - d] - centre[1 - d];
              const double w  = std::sqrt(std::max(0., R * R - o * o));
              const double e1 = std::abs(s - (centre[d] - w));
              const double e2 = std::abs(s - (centre[d] + w));
              crossing        = std::max(crossing, std::min(e1, e2) / h);
            }
        }
      return std::make_pair(Utilities::MPI::max(gradient, MPI_COMM_WORLD),
                            Utilities::MPI::max(crossing, MPI_COMM_WORLD));
    };

    const auto                before = measure(phi);
    impm::AdvectedLevelSet<2> level_set;
    level_set.reinitialize(table, phi, n_iterations);
    const auto after = measure(phi);
    deallog << "reinitialisation, " << (1u << n_refinements) << "^2 cells, "
            << n_iterations << " iterations" << std::endl;
    deallog << "  phi0: max | |grad phi| - 1 | within 3 cells " << before.first
            << ", max zero-crossing error " << before.second << " cells"
            << std::endl;
    deallog << "  phi:  max | |grad phi| - 1 | within 3 cells " << after.first
            << ", max zero-crossing error " << after.second << " cells"
            << std::endl;
    print_checksum(table, phi);
    deallog << "  | |grad phi| - 1 | < " << gradient_bound << ": "
            << yes_no(after.first < gradient_bound) << std::endl;
    deallog << "  zero crossings within " << crossing_bound
            << " cells: " << yes_no(after.second < crossing_bound) << std::endl;
  }

  // 5. A translated sphere.
  void
  sphere(const unsigned int interval,
         const double       volume_bound,
         const double       centroid_bound,
         const double       displacement_bound)
  {
    parallel::distributed::Triangulation<3> tria(MPI_COMM_WORLD);
    GridGenerator::hyper_cube(tria, 0, 1);
    tria.refine_global(5);
    impm::CellTable<3> table;
    table.update(tria);
    const unsigned int        n = table.n_cells();
    const double              h = 1. / 32;
    const double              r = 0.2;
    const Point<3>            start(0.35, 0.35, 0.35), end(0.65, 0.65, 0.65);
    const unsigned int        n_steps = 60;
    std::vector<double>       phi(n), reference(n);
    std::vector<Tensor<1, 3>> velocity(n);
    for (unsigned int c = 0; c < n; ++c)
      if (table.relevant[c])
        {
          phi[c]       = (table.centres[c] - start).norm() - r;
          reference[c] = (table.centres[c] - end).norm() - r;
          for (unsigned int d = 0; d < 3; ++d)
            velocity[c][d] = 1;
        }
    impm::AdvectedLevelSet<3> level_set;
    for (unsigned int step = 0; step < n_steps; ++step)
      {
        level_set.advect(table, velocity, 0.3 / n_steps, phi);
        if ((step + 1) % interval == 0)
          level_set.reinitialize(table, phi, 2);
      }
    const double exact = 4. / 3 * numbers::PI * r * r * r;
    const double V     = inside(table, phi);
    const double V_ref = inside(table, reference);
    Tensor<1, 3> moment;
    for (const unsigned int c : table.owned_cells)
      moment +=
        (1 - heaviside(phi[c], 1.5 * h)) * h * h * h * (table.centres[c] - end);
    moment                = Utilities::MPI::sum(moment, MPI_COMM_WORLD);
    const double change   = 100 * (V - V_ref) / V_ref;
    const double centroid = (moment / V).norm() / h;
    const double displacement =
      between(table, phi, reference) / (4 * numbers::PI * r * r) / h;
    deallog << "sphere translated by (0.3, 0.3, 0.3), 32^3 cells, " << n_steps
            << " steps, ";
    if (interval <= n_steps)
      deallog << "reinitialised every " << interval << std::endl;
    else
      deallog << "not reinitialised" << std::endl;
    deallog << "  volume of the exact sphere / 4/3 pi r^3: " << V_ref / exact
            << std::endl;
    deallog << "  volume change: " << change << "%" << std::endl;
    deallog << "  centroid error: " << centroid << " cells" << std::endl;
    deallog << "  mean zero-set displacement: " << displacement << " cells"
            << std::endl;
    print_checksum(table, phi);
    deallog << "  |volume change| < " << volume_bound
            << "%: " << yes_no(std::abs(change) < volume_bound) << std::endl;
    deallog << "  centroid error < " << centroid_bound
            << " cells: " << yes_no(centroid < centroid_bound) << std::endl;
    deallog << "  displacement < " << displacement_bound
            << " cells: " << yes_no(displacement < displacement_bound)
            << std::endl;
  }

  // 6. A grid refined where x > 1/2.
  void
  refined_grid()
  {
    parallel::distributed::Triangulation<2> tria(MPI_COMM_WORLD);
    GridGenerator::hyper_cube(tria, 0, 1);
    tria.refine_global(3);
    for (const auto &cell : tria.active_cell_iterators())
      if (cell->is_locally_owned() && cell->center()[0] > 0.5)
        cell->set_refine_flag();
    tria.execute_coarsening_and_refinement();
    impm::CellTable<2> table;
    table.update(tria);
    try
      {
        impm::AdvectedLevelSet<2>::check_uniform(table);
        deallog << "refined grid: accepted" << std::endl;
      }
    catch (const impm::InputError &e)
      {
        deallog << "refined grid: InputError: " << e.what() << std::endl;
      }
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  deallog << std::setprecision(3);

  {
    deallog << "1D translation of tanh((x - 0.3) / 0.1), L1 error on [0.4, 0.9]"
            << std::endl;
    double previous = 0;
    for (unsigned int k = 6; k <= 9; ++k)
      {
        const double e = translation_error_1d(k);
        deallog << "  " << (1u << k) << " cells: " << e;
        if (k > 6)
          deallog << ", rate " << std::log2(previous / e)
                  << ", above 2: " << yes_no(std::log2(previous / e) > 2);
        deallog << std::endl;
        previous = e;
      }
  }

  const auto circle = [](const Point<2> &x) {
    return (x - disk_centre).norm() - disk_radius;
  };
  const double circle_area      = numbers::PI * disk_radius * disk_radius;
  const double circle_perimeter = 2 * numbers::PI * disk_radius;
  rotation("circle", circle, circle_area, circle_perimeter, 7, 5, 1, 0.2);
  // Every step: the drift of the first-order subcell fix (see the header).
  rotation("circle", circle, circle_area, circle_perimeter, 7, 1, 15, 1.5);
  rotation("Zalesak's disk",
           zalesak,
           zalesak_area(),
           zalesak_perimeter(),
           7,
           5,
           5,
           0.6);
  reinitialization(7, 30, 0.03, 0.05);
  sphere(1000, 5, 0.1, 0.2);
  sphere(5, 8, 0.1, 0.2);
  refined_grid();
}
