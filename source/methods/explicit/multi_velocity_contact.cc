#include <impm/methods/explicit/multi_velocity_contact.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace impm
{
  template <int dim>
  void
  MultiVelocityContact<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Bodies");
    prm.declare_entry(
      "Contact",
      "single velocity field",
      Patterns::Selection("single velocity field|multi-velocity"),
      "single velocity field: standard MPM, all bodies on one nodal "
      "velocity field (they stick where they share nodes). multi-velocity: "
      "each body has its own nodal velocity, and where bodies meet the "
      "contact of Bardenhagen et al. (2000) lets them slide (Friction "
      "coefficient) and part, but not pass into each other "
      "(doc/solids_and_fsi.md). Needs Number of bodies >= 2 and Method = "
      "explicit or WCMPM with Scheme = USL, USF or MUSL.");
    prm.declare_entry("Friction coefficient",
                      "0",
                      Patterns::Double(0),
                      "Contact = multi-velocity: the Coulomb friction "
                      "coefficient mu between the bodies (0: frictionless).");
    prm.leave_subsection();
  }

  template <int dim>
  bool
  MultiVelocityContact<dim>::is_enabled(ParameterHandler &prm)
  {
    prm.enter_subsection("Bodies");
    const bool enabled = prm.get("Contact") == "multi-velocity";
    prm.leave_subsection();
    return enabled;
  }

  template <int dim>
  void
  MultiVelocityContact<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Bodies");
    // The pattern has checked it: finite and >= 0.
    friction_coefficient = prm.get_double("Friction coefficient");
    prm.leave_subsection();
  }

  template <int dim>
  void
  MultiVelocityContact<dim>::correct(const std::vector<BodyNodes> &bodies,
                                     const unsigned int           *owned,
                                     const unsigned int            n_owned,
                                     const Vector &node_volume) const
  {
    std::vector<unsigned int>    present;
    std::vector<std::array<double, dim>> normal(bodies.size());
    present.reserve(bodies.size());
    for (unsigned int a = 0; a < n_owned; ++a)
      {
        const unsigned int k = owned[a];
        if (k % dim != 0) // one pass per node, from its first component
          continue;
        present.clear();
        double                  m_total = 0;
        std::array<double, dim> p_total{};
        for (unsigned int b = 0; b < bodies.size(); ++b)
          {
            const double m = bodies[b].mass->local_element(k);
            if (m > 0)
              {
                present.push_back(b);
                m_total += m;
                for (unsigned int d = 0; d < dim; ++d)
                  p_total[d] += m * bodies[b].velocity->local_element(k + d);
              }
          }
        if (present.size() < 2)
          continue;
        // The bodies touch at the node only once their volumes fill its
        // share of the grid, int N_I: before that they are a gap apart.
        double volume = 0;
        for (const unsigned int b : present)
          volume += bodies[b].mass->local_element(k) / bodies[b].density;
        if (volume < node_volume.local_element(k))
          continue;
        // Outward normals from the volume gradients g_b / rho_b; with two
        // bodies one common normal (the class comment).
        for (const unsigned int b : present)
          for (unsigned int d = 0; d < dim; ++d)
            normal[b][d] =
              bodies[b].mass_gradient->local_element(k + d) / bodies[b].density;
        if (present.size() == 2)
          for (unsigned int d = 0; d < dim; ++d)
            {
              const double n = normal[present[0]][d] - normal[present[1]][d];
              normal[present[0]][d] = n;
              normal[present[1]][d] = -n;
            }
        for (const unsigned int b : present)
          {
            double length = 0;
            for (unsigned int d = 0; d < dim; ++d)
              length += normal[b][d] * normal[b][d];
            length = std::sqrt(length);
            if (!(length > 0))
              continue;
            Vector                 &v = *bodies[b].velocity;
            std::array<double, dim> relative;
            double                  approach = 0;
            for (unsigned int d = 0; d < dim; ++d)
              {
                normal[b][d] /= length;
                relative[d] = v.local_element(k + d) - p_total[d] / m_total;
                approach += relative[d] * normal[b][d];
              }
            if (!(approach > 0)) // parting or sliding: no contact
              continue;
            double tangential = 0;
            for (unsigned int d = 0; d < dim; ++d)
              {
                relative[d] -= approach * normal[b][d]; // d_t
                tangential += relative[d] * relative[d];
              }
            tangential = std::sqrt(tangential);
            // Coulomb: the tangential reduction is at most mu times the
            // normal one, and at most what sticks.
            const double slip =
              tangential > 0 ?
                std::min(friction_coefficient * approach, tangential) /
                  tangential :
                0.;
            for (unsigned int d = 0; d < dim; ++d)
              v.local_element(k + d) -=
                approach * normal[b][d] + slip * relative[d];
          }
      }
  }

  template class MultiVelocityContact<1>;
  template class MultiVelocityContact<2>;
  template class MultiVelocityContact<3>;
} // namespace impm
