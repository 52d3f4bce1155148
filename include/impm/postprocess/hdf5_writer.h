#pragma once

#include <deal.II/base/mpi.h>

#include <impm/postprocess/vtu_writer.h>

#include <cstdint>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /// The HDF5 frames and their XDMF record (doc/output.md, "HDF5 files").
  namespace HDF5
  {
    /// A dataset of a frame as its XDMF record declares it.
    struct Attribute
    {
      std::string  name;
      unsigned int n_components = 1;
      /// One value per cell (XDMF Center="Cell"), else one per node.
      bool on_cells = false;
      /// Int64, else Float32.
      bool integer = false;

      template <class Archive>
      void
      serialize(Archive &archive, const unsigned int)
      {
        archive &name &n_components &on_cells &integer;
      }
    };

    /// What the XDMF record says of one frame (the global sizes).
    struct Frame
    {
      double        time = 0;
      std::string   file; // relative to the record's folder
      std::uint64_t n_nodes = 0, n_cells = 0;
      /// 1: the material points (XDMF Polyvertex), 4: quadrilaterals, 8:
      /// hexahedra.
      unsigned int           nodes_per_cell = 1;
      unsigned int           dim            = 2;
      std::vector<Attribute> attributes;

      template <class Archive>
      void
      serialize(Archive &archive, const unsigned int)
      {
        archive &time &file &n_nodes &n_cells &nodes_per_cell &dim &attributes;
      }
    };

    /// This rank's part of a frame: nodes and cells numbered from 0 on
    /// each rank (the file numbers them on across the ranks).
    struct Piece
    {
      /// 3 coordinates per node (as the VTU pieces hold them).
      std::vector<float> location;
      /// nodes_per_cell node numbers per cell, in deal.II's vertex order.
      std::vector<unsigned int> cell_vertices;
      /// With vertices written by other ranks (on every rank alike: the
      /// node offsets are gathered): per entry of cell_vertices the rank
      /// whose nodes it numbers; else all are this rank's.
      bool                      vertices_across_ranks = false;
      std::vector<unsigned int> cell_vertex_ranks;
      unsigned int              nodes_per_cell = 1;
      std::vector<VTU::Field>   node_fields, cell_fields;
      /// With an Int64 node field named "id" after the others (on every
      /// rank alike, with or without nodes: the writes are collective).
      bool                      with_ids = false;
      std::vector<std::int64_t> ids;
    };

    /**
     * Writes @p piece of every rank to DIRECTORY/BASE.h5 with parallel HDF5
     * (one file for all ranks, collective): `nodes` (dim Float32 columns),
     * `cells` (Int64 node numbers in XDMF's vertex order) and one dataset
     * per field, rows of its components, Float32 (the `id` Int64), each
     * chunked, shuffled and deflated. HDF5 writes in place, so the file is
     * written under a temporary name that rank 0 renames once every rank
     * is done: a crash mid-write never leaves a partial BASE.h5. A frame
     * without any cell (no material point left) has no file, and the frame
     * returned has no cells, which write_xdmf_record() skips.
     */
    template <int dim>
    Frame
    write_frame(const Piece       &piece,
                const std::string &directory,
                const std::string &base,
                const double       time,
                MPI_Comm           comm);

    /// The time-series record of @p frames (XDMF 2, a temporal collection);
    /// rank 0 writes the file whole or not at all.
    void
    write_xdmf_record(const std::string        &path,
                      const std::vector<Frame> &frames,
                      MPI_Comm                  comm);
  } // namespace HDF5
} // namespace impm
