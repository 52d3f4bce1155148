// VTK XML pieces written array by array (doc/output.md).
#include <deal.II/base/exceptions.h>
#include <deal.II/base/symmetric_tensor.h>

#include <impm/particles/particle_properties.h>
#include <impm/postprocess/vtu_writer.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <string>
#include <type_traits>
#include <zlib.h>

namespace impm
{
  namespace VTU
  {
    namespace
    {
      // Base64 of @p size bytes (RFC 4648, padded), as VTK's binary format
      // wants it.
      void
      write_base64(std::ostream        &out,
                   const unsigned char *data,
                   std::size_t          size)
      {
        static const char table[] =
          "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        std::string text;
        text.reserve(4 * ((size + 2) / 3));
        for (std::size_t i = 0; i < size; i += 3)
          {
            const unsigned int  n = size - i;
            const std::uint32_t word =
              (std::uint32_t(data[i]) << 16) |
              (n > 1 ? std::uint32_t(data[i + 1]) << 8 : 0) |
              (n > 2 ? std::uint32_t(data[i + 2]) : 0);
            text += table[(word >> 18) & 63];
            text += table[(word >> 12) & 63];
            text += n > 1 ? table[(word >> 6) & 63] : '=';
            text += n > 2 ? table[word & 63] : '=';
          }
        out << text;
      }

      // One DataArray's content in VTK's compressed binary form: a header
      // of four UInt32 (one block, its size twice, the compressed size) and
      // the zlib block, each in base64, as deal.II's write_vtu writes them.
      template <typename T>
      void
      write_compressed_array(std::ostream &out, const std::vector<T> &data)
      {
        const uLong                size       = data.size() * sizeof(T);
        uLongf                     compressed = compressBound(size);
        std::vector<unsigned char> block(compressed);
        // Floating-point data hold few repeated strings: Huffman coding
        // alone compresses them nearly as far as deflate's string matching,
        // at a fraction of its cost (doc/output.md); the index arrays keep
        // the matching.
        z_stream stream{};
        int      status =
          deflateInit2(&stream,
                       Z_BEST_SPEED,
                       Z_DEFLATED,
                       15,
                       8,
                       std::is_floating_point_v<T> ? Z_HUFFMAN_ONLY
                                                   : Z_DEFAULT_STRATEGY);
        if (status == Z_OK)
          {
            stream.next_in =
              const_cast<Bytef *>(reinterpret_cast<const Bytef *>(data.data()));
            stream.avail_in  = size;
            stream.next_out  = block.data();
            stream.avail_out = compressed;
            status           = deflate(&stream, Z_FINISH);
            compressed       = stream.total_out;
            deflateEnd(&stream);
          }
        AssertThrow(status == Z_STREAM_END,
                    ExcMessage("zlib failed to compress"));
        const std::uint32_t header[4] = {1,
                                         static_cast<std::uint32_t>(size),
                                         static_cast<std::uint32_t>(size),
                                         static_cast<std::uint32_t>(
                                           compressed)};
        write_base64(out,
                     reinterpret_cast<const unsigned char *>(header),
                     sizeof(header));
        write_base64(out, block.data(), compressed);
        out << '\n';
      }

      /// VTK's cell type and its vertex order from deal.II's (lexicographic).
      template <int dim>
      std::pair<std::uint8_t, std::vector<unsigned int>>
      vtk_cell()
      {
        if (dim == 1)
          return {3, {0, 1}}; // VTK_LINE
        if (dim == 2)
          return {9, {0, 1, 3, 2}};            // VTK_QUAD
        return {12, {0, 1, 3, 2, 4, 5, 7, 6}}; // VTK_HEXAHEDRON
      }

      void
      write_field(std::ostream &out, const Field &field)
      {
        out << "    <DataArray type=\"Float32\" Name=\"" << field.name << "\"";
        if (field.n_components > 1)
          out << " NumberOfComponents=\"" << field.n_components << "\"";
        out << " format=\"binary\">\n";
        write_compressed_array(out, field.values);
        out << "    </DataArray>\n";
      }

      void
      write_header(std::ostream &out)
      {
        out << "<?xml version=\"1.0\" ?> \n"
            << "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" "
               "compressor=\"vtkZLibDataCompressor\" "
               "byte_order=\"LittleEndian\">\n"
            << "<UnstructuredGrid>\n";
      }
    } // namespace

    /// The points' scalar fields after the velocity, as doc/output.md names
    /// them: pressure, the stress components, F's components and J,
    /// material_id, rank, id.
    template <int dim>
    std::vector<std::string>
    point_scalar_names()
    {
      static const char       *axes[] = {"x", "y", "z"};
      std::vector<std::string> names  = {"pressure"};
      for (unsigned int i = 0; i < ParticleProperties<dim>::n_tensor_components;
           ++i)
        {
          const auto ij =
            SymmetricTensor<2, dim>::unrolled_to_component_indices(i);
          names.push_back(std::string("stress_") + axes[ij[0]] + axes[ij[1]]);
        }
      // Row-major, as the points store F.
      for (unsigned int i = 0; i < dim; ++i)
        for (unsigned int j = 0; j < dim; ++j)
          names.push_back(std::string("F_") + axes[i] + axes[j]);
      names.insert(names.end(), {"J", "material_id", "rank", "id"});
      return names;
    }

    std::vector<std::string>
    point_field_groups()
    {
      return {"velocity",
              "pressure",
              "stress",
              "deformation_gradient",
              "material_id",
              "rank",
              "id"};
    }

    std::vector<std::string>
    default_point_fields()
    {
      return {"velocity", "pressure", "stress", "material_id", "rank", "id"};
    }

    namespace
    {
      /// Whether the point field @p name (velocity or one of
      /// point_scalar_names()) is among @p selected.
      bool
      is_selected(const PointFieldSelection &selected, const std::string &name)
      {
        const std::string group =
          name.rfind("stress_", 0) == 0
            ? "stress"
            : (name.rfind("F_", 0) == 0 || name == "J" ? "deformation_gradient"
                                                       : name);
        return std::find(selected.begin(), selected.end(), group) !=
               selected.end();
      }
    } // namespace

    template <int dim>
    PointArrays
    point_arrays(const MaterialPoints<dim> &points,
                 const unsigned int         rank,
                 const PointFieldSelection &selected)
    {
      using Props              = ParticleProperties<dim>;
      const auto         n     = points.handler.n_locally_owned_particles();
      constexpr int      nt    = Props::n_tensor_components;
      const unsigned int width = dim == 1 ? 1 : 3;
      PointArrays        arrays;
      arrays.location.assign(3 * n, 0.f);
      // Every field's values, then the unselected ones dropped: the loop
      // over the points stays one (the fields are a few percent of a
      // frame's cost, doc/output.md).
      std::vector<std::string> names = point_scalar_names<dim>();
      names.pop_back(); // the id: an integer array
      // F and J only when chosen (not even allocated otherwise): the points
      // carry F only with a finite-strain body (the Simulator checks the
      // choice).
      constexpr unsigned int nF = dim * dim;
      const bool with_F         = is_selected(selected, "deformation_gradient");
      AssertThrow(!with_F ||
                    points.n_properties_per_point() == Props::max_n_properties,
                  ExcInternalError());
      std::vector<Field> fields = {
        {"velocity", width, std::vector<float>(width * n)}};
      for (const std::string &name : names)
        fields.push_back(
          {name,
           1,
           std::vector<float>(
             with_F || !is_selected({"deformation_gradient"}, name) ? n : 0)});
      // The id is written as an integer: a Float32 holds integers exactly
      // only to 2^24 = 16.7 million.
      arrays.with_ids = is_selected(selected, "id");
      arrays.ids.resize(arrays.with_ids ? n : 0);
      std::size_t i = 0;
      for (const auto &particle : points.handler)
        {
          const auto props = particle.get_properties();
          for (unsigned int d = 0; d < dim; ++d)
            {
              arrays.location[3 * i + d]     = particle.get_location()[d];
              fields[0].values[width * i + d] = props[Props::velocity + d];
            }
          const auto sigma = read_symmetric_tensor<dim>(&props[Props::stress]);
          fields[1].values[i] = -trace(sigma) / dim;
          for (unsigned int c = 0; c < nt; ++c)
            fields[2 + c].values[i] = props[Props::stress + c];
          if (with_F)
            {
              for (unsigned int c = 0; c < nF; ++c)
                fields[2 + nt + c].values[i] =
                  props[Props::deformation_gradient + c];
              fields[2 + nt + nF].values[i] =
                determinant(read_deformation_gradient<dim>(
                  &props[Props::deformation_gradient]));
            }
          fields[3 + nt + nF].values[i] = props[Props::material_id];
          fields[4 + nt + nF].values[i] = rank;
          if (arrays.with_ids)
            arrays.ids[i] = particle.get_id();
          ++i;
        }
      for (Field &field : fields)
        if (is_selected(selected, field.name))
          arrays.fields.push_back(std::move(field));
      return arrays;
    }

    /**
     * The material points' VTU piece written field by field from the
     * particle handler: the file deal.II's write_vtu made of the points'
     * patches (the same arrays, names and compression), without a patch
     * per point and the copies deal.II makes of them (doc/output.md).
     */
    template <int dim>
    void
    write_points(std::ostream              &out,
                 const MaterialPoints<dim> &points,
                 const unsigned int         rank,
                 const PointFieldSelection &selected)
    {
      const PointArrays arrays = point_arrays(points, rank, selected);
      const std::size_t n      = arrays.location.size() / 3;
      write_header(out);
      out << "<Piece NumberOfPoints=\"" << n << "\" NumberOfCells=\"" << n
          << "\" >\n"
          << "  <Points>\n"
          << "    <DataArray type=\"Float32\" NumberOfComponents=\"3\" "
             "format=\"binary\">\n";
      write_compressed_array(out, arrays.location);
      out << "    </DataArray>\n  </Points>\n\n  <Cells>\n"
          << "    <DataArray type=\"Int32\" Name=\"connectivity\" "
             "format=\"binary\">\n";
      std::vector<std::int32_t> index(n);
      std::iota(index.begin(), index.end(), 0);
      write_compressed_array(out, index);
      out << "    </DataArray>\n"
          << "    <DataArray type=\"Int32\" Name=\"offsets\" "
             "format=\"binary\">\n";
      for (auto &k : index)
        ++k;
      write_compressed_array(out, index);
      out
        << "    </DataArray>\n"
        << "    <DataArray type=\"UInt8\" Name=\"types\" format=\"binary\">\n";
      write_compressed_array(out,
                             std::vector<std::uint8_t>(n, 1)); // VTK_VERTEX
      out << "    </DataArray>\n  </Cells>\n"
          << "  <PointData Scalars=\"scalars\">\n";
      for (const Field &field : arrays.fields)
        write_field(out, field);
      if (arrays.with_ids)
        {
          out << "    <DataArray type=\"Int64\" Name=\"id\" "
                 "format=\"binary\">\n";
          write_compressed_array(out, arrays.ids);
          out << "    </DataArray>\n";
        }
      out << "  </PointData>\n </Piece>\n </UnstructuredGrid>\n</VTKFile>\n";
    }


    template <int dim>
    void
    write_cells(std::ostream                    &out,
                const std::vector<float>        &location,
                const std::vector<unsigned int> &cell_vertices,
                const std::vector<Field>        &point_fields,
                const std::vector<Field>        &cell_fields)
    {
      constexpr unsigned int per_cell = 1u << dim;
      const std::size_t      n_cells  = cell_vertices.size() / per_cell;
      const auto [type, order]        = vtk_cell<dim>();
      write_header(out);
      out << "<Piece NumberOfPoints=\"" << location.size() / 3
          << "\" NumberOfCells=\"" << n_cells << "\" >\n"
          << "  <Points>\n"
          << "    <DataArray type=\"Float32\" NumberOfComponents=\"3\" "
             "format=\"binary\">\n";
      write_compressed_array(out, location);
      out << "    </DataArray>\n  </Points>\n\n  <Cells>\n"
          << "    <DataArray type=\"Int32\" Name=\"connectivity\" "
             "format=\"binary\">\n";
      std::vector<std::int32_t> connectivity(cell_vertices.size());
      for (std::size_t c = 0; c < n_cells; ++c)
        for (unsigned int v = 0; v < per_cell; ++v)
          connectivity[per_cell * c + v] =
            cell_vertices[per_cell * c + order[v]];
      write_compressed_array(out, connectivity);
      out << "    </DataArray>\n"
          << "    <DataArray type=\"Int32\" Name=\"offsets\" "
             "format=\"binary\">\n";
      std::vector<std::int32_t> offsets(n_cells);
      for (std::size_t c = 0; c < n_cells; ++c)
        offsets[c] = per_cell * (c + 1);
      write_compressed_array(out, offsets);
      out
        << "    </DataArray>\n"
        << "    <DataArray type=\"UInt8\" Name=\"types\" format=\"binary\">\n";
      write_compressed_array(out, std::vector<std::uint8_t>(n_cells, type));
      out << "    </DataArray>\n  </Cells>\n  <PointData>\n";
      for (const Field &field : point_fields)
        write_field(out, field);
      out << "  </PointData>\n  <CellData>\n";
      for (const Field &field : cell_fields)
        write_field(out, field);
      out << "  </CellData>\n </Piece>\n </UnstructuredGrid>\n</VTKFile>\n";
    }

    template <int dim>
    std::vector<Declaration>
    point_declarations(const PointFieldSelection &selected)
    {
      std::vector<Declaration> arrays;
      if (is_selected(selected, "velocity"))
        arrays.push_back({"velocity", dim == 1 ? 1u : 3u, "Float32"});
      for (const std::string &name : point_scalar_names<dim>())
        if (is_selected(selected, name))
          arrays.push_back({name, 1, name == "id" ? "Int64" : "Float32"});
      return arrays;
    }

    void
    write_cells_record(std::ostream                   &out,
                       const std::vector<std::string> &pieces,
                       const std::vector<Field>       &point_fields,
                       const std::vector<Field>       &cell_fields)
    {
      const auto declarations = [](const std::vector<Field> &fields) {
        std::vector<Declaration> arrays;
        for (const Field &field : fields)
          arrays.push_back({field.name, field.n_components, "Float32"});
        return arrays;
      };
      write_record(
        out, pieces, declarations(point_fields), declarations(cell_fields));
    }

    void
    write_record(std::ostream                   &out,
                 const std::vector<std::string> &pieces,
                 const std::vector<Declaration> &point_fields,
                 const std::vector<Declaration> &cell_fields)
    {
      const auto declare = [&out](const Declaration &field) {
        out << "      <PDataArray type=\"" << field.type << "\" Name=\""
            << field.name << "\"";
        if (field.n_components > 1)
          out << " NumberOfComponents=\"" << field.n_components << "\"";
        out << " format=\"ascii\"/>\n";
      };
      out << "<?xml version=\"1.0\"?>\n"
          << "<VTKFile type=\"PUnstructuredGrid\" version=\"0.1\" "
             "byte_order=\"LittleEndian\">\n"
          << "  <PUnstructuredGrid GhostLevel=\"0\">\n"
          << "    <PPointData>\n";
      for (const Declaration &field : point_fields)
        declare(field);
      out << "    </PPointData>\n    <PCellData>\n";
      for (const Declaration &field : cell_fields)
        declare(field);
      out << "    </PCellData>\n"
          << "    <PPoints>\n"
          << "      <PDataArray type=\"Float32\" NumberOfComponents=\"3\"/>\n"
          << "    </PPoints>\n";
      for (const std::string &piece : pieces)
        out << "    <Piece Source=\"" << piece << "\"/>\n";
      out << "  </PUnstructuredGrid>\n</VTKFile>\n";
    }

#define IMPM_INSTANTIATE(dim)                                                           \
  template std::vector<std::string> point_scalar_names<dim>();                          \
  template std::vector<Declaration> point_declarations<dim>(const PointFieldSelection &); \
  template PointArrays point_arrays<dim>(const MaterialPoints<dim> &, const unsigned int, const PointFieldSelection &); \
  template void                     write_points<dim>(std::ostream &,                   \
                                  const MaterialPoints<dim> &,      \
                                  const unsigned int,               \
                                  const PointFieldSelection &);     \
  template void                     write_cells<dim>(std::ostream &,                    \
                                 const std::vector<float> &,        \
                                 const std::vector<unsigned int> &, \
                                 const std::vector<Field> &,        \
                                 const std::vector<Field> &);
    IMPM_INSTANTIATE(1)
    IMPM_INSTANTIATE(2)
    IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
  } // namespace VTU
} // namespace impm
