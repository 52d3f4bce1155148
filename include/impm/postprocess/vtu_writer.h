#pragma once

#include <deal.II/base/point.h>

#include <impm/particles/material_points.h>

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * VTK's XML unstructured-grid pieces written array by array: each array
   * zlib-compressed (best speed) in one block and base64-encoded, the
   * layout deal.II's write_vtu gives them (doc/output.md), so that the
   * output costs what the data are and no copies of them.
   */
  namespace VTU
  {
    /// A named Float32 array with @p n_components values per entry.
    struct Field
    {
      std::string        name;
      unsigned int       n_components;
      std::vector<float> values;
    };

    /// The points' scalar fields after the velocity, as doc/output.md names
    /// them: pressure, the stress components, the deformation gradient's
    /// components F_xx, F_xy, ... (row-major) and J = det F, material_id,
    /// rank, id (the last an Int64 array in the VTU files).
    template <int dim>
    std::vector<std::string>
    point_scalar_names();

    /// The point fields a frame holds (Postprocess/Output fields): names of
    /// point_field_groups(); "stress" stands for all stress components.
    using PointFieldSelection = std::vector<std::string>;

    /// velocity, pressure, stress, deformation_gradient, material_id,
    /// rank, id: the choices of Postprocess/Output fields, in the order the
    /// frames hold them. deformation_gradient (F's components and J) needs
    /// points that carry F (a finite-strain body).
    std::vector<std::string>
    point_field_groups();

    /// The choices but deformation_gradient: Output fields' default.
    std::vector<std::string>
    default_point_fields();

    /// The arrays of the material points owned by this rank, which the VTU
    /// and the HDF5 frames write (doc/output.md, "Point fields"): 3
    /// coordinates per point, the @p selected fields (velocity, then
    /// point_scalar_names() but the id) and, if selected, the ids.
    struct PointArrays
    {
      std::vector<float>        location;
      std::vector<Field>        fields;
      bool                      with_ids = false;
      std::vector<std::int64_t> ids;
    };
    template <int dim>
    PointArrays
    point_arrays(const MaterialPoints<dim>  &points,
                 const unsigned int          rank,
                 const PointFieldSelection  &selected);

    /// The material points owned by this rank as VTK vertices with their
    /// fields (doc/output.md, "Point fields").
    template <int dim>
    void
    write_points(std::ostream              &out,
                 const MaterialPoints<dim> &points,
                 const unsigned int         rank,
                 const PointFieldSelection &selected);

    /**
     * Cells given by @p cell_vertices (2^dim indices into the vertices per
     * cell, in deal.II's vertex order; @p location has 3 coordinates per
     * vertex), with fields at the vertices and on
     * the cells. Each vertex is written once, and a cell field once per
     * cell (VTK's CellData), unlike deal.II's DataOut, which writes a patch
     * with its own vertices per cell.
     */
    template <int dim>
    void
    write_cells(std::ostream                    &out,
                const std::vector<float>        &location,
                const std::vector<unsigned int> &cell_vertices,
                const std::vector<Field>        &point_fields,
                const std::vector<Field>        &cell_fields);

    /// An array as a .pvtu record declares it: name, components, VTK type.
    struct Declaration
    {
      std::string  name;
      unsigned int n_components;
      std::string  type;
    };

    /// The arrays write_points() writes, in its order.
    template <int dim>
    std::vector<Declaration>
    point_declarations(const PointFieldSelection &selected);

    /// The .pvtu record of pieces with these point and cell arrays.
    void
    write_record(std::ostream                   &out,
                 const std::vector<std::string> &pieces,
                 const std::vector<Declaration> &point_arrays,
                 const std::vector<Declaration> &cell_arrays);

    /// The .pvtu record of the pieces write_cells() wrote with these
    /// fields.
    void
    write_cells_record(std::ostream                   &out,
                       const std::vector<std::string> &pieces,
                       const std::vector<Field>       &point_fields,
                       const std::vector<Field>       &cell_fields);
  } // namespace VTU
} // namespace impm
