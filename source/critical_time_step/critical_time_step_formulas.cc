#include <impm/critical_time_step/critical_time_step_formulas.h>

#include <cmath>
#include <limits>

namespace impm
{
  namespace CriticalTimeStepFormulas
  {
    namespace
    {
      // 1 / M, with a massless node dropped (no degree of freedom).
      double
      inverse(const double nodal_mass)
      {
        return nodal_mass > 0 ? 1. / nodal_mass : 0.;
      }

      // alpha from 8 / alpha^2; no stiffness means no limit.
      double
      alpha_from(const double eight_over_alpha_squared)
      {
        return eight_over_alpha_squared > 0
                 ? std::sqrt(8. / eight_over_alpha_squared)
                 : std::numeric_limits<double>::infinity();
      }
    } // namespace

    double
    alpha_two_cell_usl(const CellMoments     &cell_1,
                       const CellMoments     &cell_2,
                       const PairNodalMasses &masses)
    {
      const double m1 = cell_1.mass, m2 = cell_2.mass;
      const double iL = inverse(masses.left), iI = inverse(masses.middle),
                   iR = inverse(masses.right);
      const double a = m1 * (iL + iI), b = m2 * (iI + iR); // m1 C1, m2 C2
      return alpha_from(a + b +
                        std::sqrt((a - b) * (a - b) + 4 * m1 * m2 * iI * iI));
    }

    double
    alpha_two_cell_musl(const CellMoments     &cell_1,
                        const CellMoments     &cell_2,
                        const PairNodalMasses &masses)
    {
      // Eq. 60-61 with the sums over points written by the moments: for a
      // point of cell 1, N_{I-1} = 1 - s and N_I = s; for one of cell 2,
      // N_I = 1 - s and N_{I+1} = s; C^p_J = m_p N_Jp / M_J.
      const double m1 = cell_1.mass, m2 = cell_2.mass;
      const double iL = inverse(masses.left), iI = inverse(masses.middle),
                   iR = inverse(masses.right);
      // sum over both cells of N_Ip C^p_I
      const double middle_middle =
        (cell_1.upper_upper + cell_2.lower_lower) * iI;
      const double A =
        m1 * iL * (cell_1.lower_lower * iL - cell_1.lower_upper * iI) +
        m1 * iI * (middle_middle - cell_1.lower_upper * iL);
      const double B =
        m2 * iI * (middle_middle - cell_2.lower_upper * iR) +
        m2 * iR * (cell_2.upper_upper * iR - cell_2.lower_upper * iI);
      const double coupling =
        cell_1.lower_upper * iL + cell_2.lower_upper * iR - middle_middle;
      return alpha_from(A + B +
                        std::sqrt((A - B) * (A - B) +
                                  4 * m1 * m2 * iI * iI * coupling * coupling));
    }

    double
    alpha_one_cell(const CellMoments &cell,
                   const double       lower_mass,
                   const double       upper_mass)
    {
      const double s = cell.mass * (inverse(lower_mass) + inverse(upper_mass));
      return s > 0 ? 2. / std::sqrt(s)
                   : std::numeric_limits<double>::infinity();
    }
  } // namespace CriticalTimeStepFormulas
} // namespace impm
