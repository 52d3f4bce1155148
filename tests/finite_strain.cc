// The finite-strain solids (doc/solids_and_fsi.md), neo-Hookean and St.
// Venant-Kirchhoff, in 2D (plane strain) and 3D, E = 1e6 Pa, nu = 0.3.
//
// Independent facts checked:
// - uniaxial stretch F = diag(s, 1, 1) and simple shear F = I + g e1 x e2:
//   the Cauchy stress against the closed forms written out here by hand
//   (Bonet & Wood 2008 ch. 6; for SVK sigma_12 = mu g + (lambda/2 + mu) g^3),
//   within 1e-12 relative;
// - hyperelasticity: sigma = (1/J) dpsi/dF F^T, the derivative of the strain
//   energy by central differences, at a general F, within 1e-6;
// - the small-strain limit: at strain 1e-7 the stress of the linear elastic
//   law lambda tr(eps) I + 2 mu eps within 1e-5;
// - the longitudinal modulus of the critical time step is the Lie
//   derivative of the Kirchhoff stress, (d tau_dd / d ln stretch_d -
//   2 tau_dd) / J, by central differences at a general F, within 1e-6;
// - objectivity of the F update the engine uses: a quarter turn of a
//   rigid spin in 100 steps leaves F orthogonal (F^T F = I within 1e-13)
//   and the stress zero (within 1e-9 E), where the forward update
//   F <- (I + dt L) F has stretched the body by 2.5 %; a body stretched
//   by 10 % and then turned by 90 deg has its stress turned with it (the
//   rate-form linear elastic model keeps the stress axes: its sigma_xx
//   stays);
// - a neo-Hookean and a St. Venant-Kirchhoff block spinning freely (5 rad/s,
//   no gravity, MUSL) through half a turn: the total energy is conserved
//   within 0.5 % and the momentum stays zero.
#include <impm/materials/linear_elastic.h>
#include <impm/materials/neo_hookean.h>
#include <impm/materials/st_venant_kirchhoff.h>

#include <cmath>

#include "tests.h"

namespace
{
  const double youngs = 1e6, nu = 0.3;
  const double lambda = youngs * nu / ((1 + nu) * (1 - 2 * nu));
  const double mu     = youngs / (2 * (1 + nu));

  template <template <int> class Model, int dim>
  Model<dim>
  make_model()
  {
    ParameterHandler prm;
    impm::LinearElastic<dim>::declare_parameters(prm);
    prm.enter_subsection("Material");
    prm.set("Young's modulus", youngs);
    prm.set("Poisson's ratio", nu);
    prm.leave_subsection();
    Model<dim> model;
    model.parse_parameters(prm);
    return model;
  }

  template <int dim>
  double
  max_abs(const Tensor<2, dim> &t)
  {
    double m = 0;
    for (unsigned int i = 0; i < dim; ++i)
      for (unsigned int j = 0; j < dim; ++j)
        m = std::max(m, std::abs(t[i][j]));
    return m;
  }

  /// A general deformation with J = det F > 0.
  template <int dim>
  Tensor<2, dim>
  general_F()
  {
    Tensor<2, dim> F;
    for (unsigned int i = 0; i < dim; ++i)
      for (unsigned int j = 0; j < dim; ++j)
        F[i][j] = (i == j ? 1.1 + 0.07 * i : 0.) + 0.13 * std::sin(1. + 3 * i + j);
    return F;
  }

  template <template <int> class Model, int dim>
  void
  check_model(const std::string &label, const bool neo_hookean)
  {
    const Model<dim> model = make_model<Model, dim>();
    deallog << label << " " << dim << "D" << std::endl;

    // Uniaxial stretch.
    const double   s = 1.3;
    Tensor<2, dim> F = unit_symmetric_tensor<dim>();
    F[0][0]          = s;
    Tensor<2, dim> expected;
    if (neo_hookean)
      {
        expected[0][0] = mu * (s * s - 1) / s + lambda * std::log(s) / s;
        for (unsigned int d = 1; d < dim; ++d)
          expected[d][d] = lambda * std::log(s) / s;
      }
    else
      {
        expected[0][0] = s * (lambda + 2 * mu) * (s * s - 1) / 2;
        for (unsigned int d = 1; d < dim; ++d)
          expected[d][d] = lambda * (s * s - 1) / (2 * s);
      }
    double error = max_abs<dim>(Tensor<2, dim>(model.cauchy_stress(F)) - expected) /
                   max_abs(expected);
    deallog << "  uniaxial stretch 1.3: sigma_xx = " << expected[0][0]
            << " Pa, closed form within 1e-12: " << yes_no(error < 1e-12)
            << std::endl;

    // Simple shear.
    const double g = 0.4;
    F              = unit_symmetric_tensor<dim>();
    F[0][1]        = g;
    expected       = 0;
    if (neo_hookean)
      {
        expected[0][0] = mu * g * g;
        expected[0][1] = expected[1][0] = mu * g;
      }
    else
      {
        const double g2 = g * g;
        expected[0][0]  = lambda * g2 / 2 + 2 * mu * g2 + lambda * g2 * g2 / 2 +
                         mu * g2 * g2;
        expected[0][1] = expected[1][0] = mu * g + (lambda / 2 + mu) * g2 * g;
        expected[1][1]                  = lambda * g2 / 2 + mu * g2;
        if (dim == 3)
          expected[2][2] = lambda * g2 / 2;
      }
    error = max_abs<dim>(Tensor<2, dim>(model.cauchy_stress(F)) - expected) /
            max_abs(expected);
    deallog << "  simple shear 0.4: sigma_xy = " << expected[0][1]
            << " Pa, closed form within 1e-12: " << yes_no(error < 1e-12)
            << std::endl;

    // sigma = (1/J) dpsi/dF F^T at a general F.
    F                = general_F<dim>();
    const double   J = determinant(F);
    const double   h = 1e-6;
    Tensor<2, dim> P;
    for (unsigned int i = 0; i < dim; ++i)
      for (unsigned int j = 0; j < dim; ++j)
        {
          Tensor<2, dim> Fp = F, Fm = F;
          Fp[i][j] += h;
          Fm[i][j] -= h;
          P[i][j] = (model.strain_energy_density(Fp) -
                     model.strain_energy_density(Fm)) /
                    (2 * h);
        }
    const Tensor<2, dim> from_energy = P * transpose(F) / J;
    error = max_abs<dim>(Tensor<2, dim>(model.cauchy_stress(F)) - from_energy) /
            max_abs(from_energy);
    deallog << "  sigma = dpsi/dF F^T / J at J = " << J
            << " within 1e-6: " << yes_no(error < 1e-6) << std::endl;

    // The small-strain limit.
    const double eps = 1e-7;
    F                = unit_symmetric_tensor<dim>();
    F[0][0] += eps;
    F[0][1] += 0.5 * eps;
    F[1][0] += 0.5 * eps;
    Tensor<2, dim> linear;
    linear[0][0] = (lambda + 2 * mu) * eps;
    for (unsigned int d = 1; d < dim; ++d)
      linear[d][d] = lambda * eps;
    linear[0][1] = linear[1][0] = mu * eps;
    error = max_abs<dim>(Tensor<2, dim>(model.cauchy_stress(F)) - linear) /
            max_abs(linear);
    deallog << "  small strain: the linear elastic stress within 1e-5: "
            << yes_no(error < 1e-5) << std::endl;

    // The longitudinal modulus: the Lie derivative of tau along e_d x e_d.
    F                       = general_F<dim>();
    double worst_modulus    = 0;
    for (unsigned int d = 0; d < dim; ++d)
      {
        const auto tau = [&](const double a) {
          Tensor<2, dim> G = unit_symmetric_tensor<dim>();
          G[d][d]          = std::exp(a);
          const Tensor<2, dim> Fa = G * F;
          return determinant(Fa) * model.cauchy_stress(Fa)[d][d];
        };
        const double lie =
          ((tau(h) - tau(-h)) / (2 * h) - 2 * tau(0.)) / determinant(F);
        worst_modulus = std::max(
          worst_modulus,
          std::abs(model.longitudinal_modulus(F, d) - lie) / std::abs(lie));
      }
    deallog << "  longitudinal modulus = Lie derivative of tau within 1e-6: "
            << yes_no(worst_modulus < 1e-6) << std::endl;
  }

  /// The F update of the engine and, for comparison, the forward one.
  template <int dim>
  void
  check_rotation()
  {
    deallog << "rotation " << dim << "D" << std::endl;
    const auto   model   = make_model<impm::NeoHookean, dim>();
    const auto   elastic = make_model<impm::LinearElastic, dim>();
    const double omega = 1, turn = M_PI / 2 / omega;
    const unsigned int n_steps = 100;
    const double       dt      = turn / n_steps;
    Tensor<2, dim>     spin; // rotation about z: v = omega (-y, x)
    spin[0][1] = -omega;
    spin[1][0] = omega;

    Tensor<2, dim> F = unit_symmetric_tensor<dim>(), F_forward = F;
    for (unsigned int n = 0; n < n_steps; ++n)
      {
        F = impm::Hyperelastic<dim>::updated_deformation_gradient(F, spin, dt);
        F_forward = F_forward + dt * spin * F_forward;
      }
    const Tensor<2, dim> identity = unit_symmetric_tensor<dim>();
    deallog << "  quarter turn in 100 steps: F^T F = I within 1e-13: "
            << yes_no(max_abs<dim>(transpose(F) * F - identity) < 1e-13)
            << ", F_xy = " << F[0][1]
            << ", stress zero within 1e-9 E: "
            << yes_no(max_abs<dim>(Tensor<2, dim>(model.cauchy_stress(F))) <
                      1e-9 * youngs)
            << std::endl;
    deallog << "  the forward update (I + dt L) F: J - 1 = "
            << determinant(F_forward) - 1 << std::endl;

    // Stretch by 10 % along x in 100 steps, then the quarter turn.
    Tensor<2, dim> stretch;
    stretch[0][0] = std::log(1.1) / turn;
    F             = identity;
    SymmetricTensor<2, dim> sigma_rate; // the linear elastic rate form
    for (unsigned int n = 0; n < 2 * n_steps; ++n)
      {
        const Tensor<2, dim> L = n < n_steps ? stretch : spin;
        F = impm::Hyperelastic<dim>::updated_deformation_gradient(F, L, dt);
        sigma_rate += elastic.stress_increment(symmetrize(L) * dt);
      }
    Tensor<2, dim> F_stretched = identity;
    F_stretched[0][0]          = 1.1;
    const SymmetricTensor<2, dim> before = model.cauchy_stress(F_stretched);
    const SymmetricTensor<2, dim> after  = model.cauchy_stress(F);
    deallog << "  stretched 10 % then turned: neo-Hookean sigma_yy = "
            << after[1][1] << " (sigma_xx before " << before[0][0]
            << "), sigma_xx = " << after[0][0] << " (sigma_yy before "
            << before[1][1] << "): turned within 1e-4: "
            << yes_no(std::abs(after[1][1] - before[0][0]) <
                        1e-4 * before[0][0] &&
                      std::abs(after[0][0] - before[1][1]) <
                        1e-4 * before[0][0])
            << std::endl;
    deallog << "  linear elastic (rate form) after the turn: sigma_xx = "
            << sigma_rate[0][0] << ", sigma_yy = " << sigma_rate[1][1]
            << " (not turned)" << std::endl;
  }

  void
  check_spinning_block(const std::string &model)
  {
    const std::string prm = R"(
set Dimension = 2
set End time  = 0.6
subsection Grid
  set Lower corner = 0, 0
  set Upper corner = 2, 2
  set Cell size    = 0.025
end
subsection Gravity
  set Vector = 0, 0
end
subsection Material
  set Model           = )" + model + R"(
  set Density         = 1000
  set Young's modulus = 1e6
  set Poisson's ratio = 0.3
end
subsection Material points
  set Particles per cell = 2
  subsection Region
    set Function expression = (abs(x - 1) < 0.25 && abs(y - 1) < 0.25) ? 1 : 0
  end
  subsection Initial velocity
    set Function expression = -5*(y - 1); 5*(x - 1)
  end
end
subsection Time stepping
  set Scheme     = MUSL
  set CFL number = 0.2
end
subsection Postprocess
  set Output interval        = 0.1
  set Output format          = none
  set List of postprocessors = energy
end
)";
    std::ostringstream progress;
    auto               sim = make_simulator<2>(prm, "spin_output", progress);
    sim->run();
    const auto columns = sim->get_statistics().columns();
    const auto rows    = sim->get_statistics().rows();
    const auto column  = [&](const std::string &name) {
      return std::find(columns.begin(), columns.end(), name) - columns.begin();
    };
    const auto energy = [&](const std::vector<double> &row) {
      return row[column("kinetic_energy")] + row[column("strain_energy")];
    };
    double worst_drift = 0, worst_momentum = 0;
    for (const auto &row : rows)
      {
        worst_drift =
          std::max(worst_drift, std::abs(energy(row) / energy(rows[0]) - 1));
        worst_momentum = std::max({worst_momentum,
                                   std::abs(row[column("momentum_x")]),
                                   std::abs(row[column("momentum_y")])});
      }
    deallog << model << " block spinning for 0.6 s: energy "
            << energy(rows[0]) << " J, conserved within 0.5 %: "
            << yes_no(worst_drift < 5e-3)
            << ", momentum zero within 1e-9 kg m/s: "
            << yes_no(worst_momentum < 1e-9) << std::endl;
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  check_model<impm::NeoHookean, 2>("neo-Hookean", true);
  check_model<impm::NeoHookean, 3>("neo-Hookean", true);
  check_model<impm::StVenantKirchhoff, 2>("St. Venant-Kirchhoff", false);
  check_model<impm::StVenantKirchhoff, 3>("St. Venant-Kirchhoff", false);
  check_rotation<2>();
  check_rotation<3>();
  check_spinning_block("neo-Hookean");
  check_spinning_block("St. Venant-Kirchhoff");
}
