#pragma once

namespace impm
{
  /**
   * The 1D critical time step coefficients of seed 2 section 4, for one
   * two-cell pair: cell 1 between the nodes I-1 and I, cell 2 between I and
   * I+1 (seed 2 Fig. 3). Each coefficient alpha multiplies the cell-size
   * time step h / c of the pair (eq. 44, 59, 72); in 2D and 3D they are
   * evaluated per direction with the decoupled directional masses (eq. 78).
   *
   * A nodal mass of exactly zero means the node carries no degree of freedom
   * (the grid update skips it), so its terms are dropped; a small positive
   * mass is kept, and USL's coefficient then falls towards zero as the paper
   * shows.
   */
  namespace CriticalTimeStepFormulas
  {
    /**
     * Mass moments of one cell's material points along one grid direction,
     * with s in [0, 1] a point's reference coordinate in that direction:
     * the lower node's shape value is 1 - s, the upper node's s.
     */
    struct CellMoments
    {
      unsigned int n_points    = 0; ///< number of points
      double       mass        = 0; ///< sum m_p (m_1 or m_2 of eq. 42)
      double       lower       = 0; ///< sum m_p (1 - s): the lower node's share
      double       upper       = 0; ///< sum m_p s: the upper node's share
      double       lower_lower = 0; ///< sum m_p (1 - s)^2
      double       lower_upper = 0; ///< sum m_p s (1 - s)
      double       upper_upper = 0; ///< sum m_p s^2
      /// Largest squared sound speed (M + sigma_dd) / rho_p of the points
      /// (eq. 45, with eq. 73's modification when it is on).
      double max_sound_speed_squared = 0;

      /// For the ghost exchange of deal.II (boost serialization).
      template <class Archive>
      void
      serialize(Archive &archive, const unsigned int)
      {
        archive &n_points &mass &lower &upper &lower_lower &lower_upper
          &upper_upper &max_sound_speed_squared;
      }

      void
      add(const double m_p, const double s, const double sound_speed_squared)
      {
        ++n_points;
        mass += m_p;
        lower += m_p * (1 - s);
        upper += m_p * s;
        lower_lower += m_p * (1 - s) * (1 - s);
        lower_upper += m_p * s * (1 - s);
        upper_upper += m_p * s * s;
        if (sound_speed_squared > max_sound_speed_squared)
          max_sound_speed_squared = sound_speed_squared;
      }
    };

    /// The lumped masses of the pair's nodes I-1, I, I+1 (eq. 40).
    struct PairNodalMasses
    {
      double left   = 0;
      double middle = 0;
      double right  = 0;
    };

    /// Partly reconstructed: only the pair's own points (seed 2 section
    /// 5.1.1; eq. 78 per direction).
    inline PairNodalMasses
    partly_reconstructed(const CellMoments &cell_1, const CellMoments &cell_2)
    {
      return {cell_1.lower, cell_1.upper + cell_2.lower, cell_2.upper};
    }

    /// USL two-cell coefficient, eq. 41-46:
    /// 8 / alpha^2 = m1 C1 + m2 C2 + sqrt((m1 C1 - m2 C2)^2 + 4 m1 m2 / M_I^2).
    double
    alpha_two_cell_usl(const CellMoments     &cell_1,
                       const CellMoments     &cell_2,
                       const PairNodalMasses &masses);

    /// MUSL (and USF) two-cell coefficient, eq. 58-61.
    double
    alpha_two_cell_musl(const CellMoments     &cell_1,
                        const CellMoments     &cell_2,
                        const PairNodalMasses &masses);

    /// USL one-cell coefficient of cell 1 alone, eq. 75:
    /// alpha = 2 / sqrt(m1 / M_{I-1} + m1 / M_I).
    double
    alpha_one_cell(const CellMoments &cell,
                   const double       lower_mass,
                   const double       upper_mass);
  } // namespace CriticalTimeStepFormulas
} // namespace impm
