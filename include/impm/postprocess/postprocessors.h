#pragma once

#include <deal.II/base/parameter_handler.h>

#include <impm/checkpoint/saved_state.h>
#include <impm/postprocess/interface.h>
#include <impm/postprocess/output_writer.h>

#include <memory>
#include <string>
#include <vector>

namespace impm
{
  using namespace dealii;

  /**
   * Owns subsection Postprocess (Output interval, Output format, List of
   * postprocessors, and the subsections the registered postprocessors
   * declare) and the selected postprocessors, built from the registry by
   * name (interface.h).
   */
  template <int dim>
  class Postprocessors
  {
  public:
    static void
    declare_parameters(ParameterHandler &prm);
    void
    parse_parameters(ParameterHandler &prm);

    void
    initialize(const SimulationState<dim> &state);
    std::vector<std::string>
    column_names() const;
    std::vector<double>
    values(const SimulationState<dim> &state) const;

    /// Postprocessor::save_state() of each, as the entry
    /// `postprocessor/<name>` (spaces in the name written as '_'), so that a
    /// checkpoint is read by name (doc/checkpoint.md).
    void
    save(SavedState &state) const;
    /// Reads what save() wrote; InputError naming the postprocessor when
    /// the checkpoint has one this run has not selected, or the other way
    /// round.
    void
    load(const SavedState &state);

    double      output_interval = 0;
    OutputFormat output_format  = OutputFormat::vtu;
    /// A grid frame with every this many-th output (0: none).
    unsigned int outputs_per_grid_frame = 1;
    /// The point fields of the particle frames (VTU::point_field_groups()).
    std::vector<std::string> output_fields;

  private:
    /// The selected postprocessors with their names, in the order of List
    /// of postprocessors (the order of the statistics columns).
    std::vector<std::pair<std::string, std::unique_ptr<Postprocessor<dim>>>>
      postprocessors;
  };
} // namespace impm
