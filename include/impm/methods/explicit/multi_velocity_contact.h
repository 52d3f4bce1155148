#pragma once

#include <deal.II/base/parameter_handler.h>

#include <deal.II/lac/la_parallel_vector.h>

#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * `Bodies/Contact = multi-velocity`: the contact of Bardenhagen, Brackbill
   * & Sulsky (2000) between the bodies of a scene (doc/solids_and_fsi.md,
   * "Multi-velocity contact"). Each body has its own nodal mass, momentum
   * and velocity (ExplicitMPM maps, updates and reads them body by body);
   * at a node where two or more bodies touch, a body that moves towards
   * the others, relative to their centre of mass, has its normal velocity
   * relative to it removed and its tangential one reduced by Coulomb
   * friction; bodies that part keep their own velocities. Without it all
   * bodies share one velocity field: they stick where they touch.
   *
   * With m_b, v_b the nodal mass and velocity of body b and
   * v_cm = sum_b m_b v_b / sum_b m_b, the outward unit normal n_b of body b
   * and d = v_b - v_cm, the body approaches when d . n_b > 0, and then
   *
   *   v_b <- v_b - (d . n_b) n_b - min(mu d . n_b, |d_t|) d_t / |d_t|,
   *   d_t = d - (d . n_b) n_b
   *
   * (Bardenhagen et al. 2000, their normal and Coulomb friction
   * corrections): mu = 0 slides freely, a large mu sticks (v_b = v_cm).
   *
   * The normal is from the body's volume gradient g_b / rho_b, with
   * g_b = sum_p m_p grad N_Ip, which points out of the body (it
   * approximates -int N_I grad rho). With two bodies at the node
   * n_1 = -n_2 along g_1 / rho_1 - g_2 / rho_2: one common normal keeps the
   * momentum exact (the corrections of the two bodies cancel). With more,
   * each body's own.
   *
   * Bodies touch at a node only when their volumes there, sum_b m_b / rho_b,
   * fill its share of the grid, int N_I: two bodies whose surfaces meet
   * along a node fill half of it each. Bodies a cell apart share nodes but
   * not a surface, and a correction there stops them a gap apart, at a
   * node where each has little mass; that made the bodies gain energy at
   * every impact (doc/solids_and_fsi.md, measured: 21 % in a 1D collision
   * of two bars).
   */
  template <int dim>
  class MultiVelocityContact
  {
  public:
    using Vector = LinearAlgebra::distributed::Vector<double>;

    /// Bodies/Contact and Bodies/Friction coefficient.
    static void
    declare_parameters(ParameterHandler &prm);

    /// Whether Bodies/Contact is multi-velocity.
    static bool
    is_enabled(ParameterHandler &prm);

    void
    parse_parameters(ParameterHandler &prm);

    /// The Coulomb friction coefficient mu.
    double friction_coefficient = 0;

    /// One body's nodal fields at the correction: its mass (per
    /// component, the engine's layout), its mass gradient
    /// sum_p m_p grad N_Ip (component a of the gradient in component a's
    /// entry) and the velocity that is corrected.
    struct BodyNodes
    {
      /// The body's reference density rho_b.
      double        density;
      const Vector *mass;
      const Vector *mass_gradient;
      Vector       *velocity;
    };

    /// Corrects the bodies' velocities at the locally owned entries
    /// @p owned (the first entry of each node's dim, the engine's owned
    /// layout: vertex by vertex, component fastest; the others skipped)
    /// where the bodies' volumes fill @p node_volume (int N_I). Writes
    /// owned entries only; the caller applies the constraints and updates
    /// the ghosts.
    void
    correct(const std::vector<BodyNodes> &bodies,
            const unsigned int           *owned,
            const unsigned int            n_owned,
            const Vector                 &node_volume) const;
  };
} // namespace impm
