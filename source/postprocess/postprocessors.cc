#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>
#include <impm/postprocess/postprocessors.h>
#include <impm/postprocess/vtu_writer.h>

#include <set>

namespace impm
{
  namespace
  {
    /// The entry of postprocessor @p name in a checkpoint: SavedState's
    /// lines end the entry name at the first space, so spaces become '_'
    /// (no registered name contains '_').
    std::string
    entry_name(const std::string &name)
    {
      std::string entry = name;
      for (char &c : entry)
        if (c == ' ')
          c = '_';
      return "postprocessor/" + entry;
    }
  } // namespace

  template <int dim>
  void
  Postprocessors<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Postprocess");
    prm.declare_entry(
      "Output interval",
      "0.1",
      Patterns::Double(0),
      "Simulated time (s) between two outputs (statistics.csv rows and "
      "VTU files), > 0. The initial state and the end time are always "
      "written.");
    prm.declare_entry(
      "Output format",
      "vtu",
      Patterns::Selection(output_format_name(OutputFormat::vtu) + "|" +
                          output_format_name(OutputFormat::hdf5) + "|" +
                          output_format_name(OutputFormat::none)),
      "vtu: particles_NNNNN.pvtu and grid_NNNNN.pvtu with particles.pvd and "
      "grid.pvd for ParaView; hdf5: particles_NNNNN.h5 and grid_NNNNN.h5 "
      "(parallel HDF5, one file for all ranks) with particles.xdmf and "
      "grid.xdmf for ParaView (Xdmf reader); none: only statistics.csv.");
    {
      std::string groups, all, defaults;
      for (const std::string &group : VTU::point_field_groups())
        {
          groups += (groups.empty() ? "" : "|") + group;
          all += (all.empty() ? "" : ", ") + group;
        }
      for (const std::string &group : VTU::default_point_fields())
        defaults += (defaults.empty() ? "" : ", ") + group;
      prm.declare_entry(
        "Output fields",
        defaults,
        Patterns::MultipleSelection(groups),
        "The point fields of the particle frames (vtu and hdf5), a list of " +
          all +
          " (stress: all its components; deformation_gradient: F's "
          "components F_xx, F_xy, ... and J = det F, for the points of a "
          "finite-strain body only); the points' positions are always "
          "written. A large run keeps its frames small with fewer fields. "
          "The grid frames hold all grid fields.");
    }
    // The names come from the registry, in its fixed listing order.
    std::string names;
    for (const auto &info : registered_postprocessors<dim>())
      names += (names.empty() ? "" : "|") + info.name;
    prm.declare_entry(
      "Outputs per grid frame",
      "1",
      Patterns::Integer(0, 1000000000),
      "A grid frame (grid_NNNNN) is written with every this many-th output, "
      "the first included, and with the end time's (or a failed or stopped "
      "run's last state): 1 with every output, 0 never. The particle "
      "frames and the statistics rows are written at every output. A grid "
      "frame has the number of its output, so grid_00000, grid_00005, ... "
      "with 5; grid.pvd and grid.xdmf list the grid frames written.");
    prm.declare_entry(
      "List of postprocessors",
      "",
      Patterns::MultipleSelection(names),
      "Comma list of postprocessors that add columns to statistics.csv.");
    // Each postprocessor's own subsection, declared whether it is selected
    // or not (a parameter file may set it either way).
    for (const auto &info : registered_postprocessors<dim>())
      info.declare_parameters(prm);
    prm.leave_subsection();
  }

  template <int dim>
  void
  Postprocessors<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Postprocess");
    output_interval = prm.get_double("Output interval");
    if (!(output_interval > 0))
      throw InputError(
        "Postprocess/Output interval = " + prm.get("Output interval") +
        " is not allowed: it must be > 0.");
    outputs_per_grid_frame = prm.get_integer("Outputs per grid frame");
    output_fields =
      Utilities::split_string_list(prm.get("Output fields"));
    for (const OutputFormat format :
         {OutputFormat::vtu, OutputFormat::hdf5, OutputFormat::none})
      if (output_format_name(format) == prm.get("Output format"))
        output_format = format;
    // XDMF, the HDF5 frames' record, has geometries of 2 and 3 coordinates
    // only.
    if (dim == 1 && output_format == OutputFormat::hdf5)
      throw InputError("Postprocess/Output format = hdf5 is not available "
                       "with Dimension = 1 (the XDMF records of the HDF5 "
                       "frames describe 2 or 3 space dimensions only): use "
                       "vtu.");
    const auto registered = registered_postprocessors<dim>();
    postprocessors.clear();
    for (const std::string &name :
         Utilities::split_string_list(prm.get("List of postprocessors")))
      for (const auto &info : registered)
        if (info.name == name) // the pattern admits registered names only
          {
            auto postprocessor = info.create();
            postprocessor->parse_parameters(prm);
            postprocessors.emplace_back(name, std::move(postprocessor));
          }
    prm.leave_subsection();
  }

  template <int dim>
  void
  Postprocessors<dim>::initialize(const SimulationState<dim> &state)
  {
    for (auto &[name, p] : postprocessors)
      p->initialize(state);
  }

  template <int dim>
  void
  Postprocessors<dim>::save(SavedState &state) const
  {
    for (const auto &[name, p] : postprocessors)
      state.set_string(entry_name(name), p->save_state());
  }

  template <int dim>
  void
  Postprocessors<dim>::load(const SavedState &state)
  {
    // The checkpoint must have been written with the same postprocessors:
    // each one's state, and the statistics columns, belong to it.
    std::set<std::string> selected;
    for (const auto &[name, p] : postprocessors)
      {
        selected.insert(entry_name(name));
        if (!state.has(entry_name(name)))
          throw InputError(
            "the checkpoint was written without the postprocessor '" + name +
            "', which this run's Postprocess/List of postprocessors names: "
            "resume with the List of postprocessors of the checkpoint.");
      }
    const std::string prefix = "postprocessor/";
    for (const auto &[entry, text] : state.strings)
      if (entry.rfind(prefix, 0) == 0 && selected.count(entry) == 0)
        {
          std::string name = entry.substr(prefix.size());
          for (char &c : name)
            if (c == '_')
              c = ' ';
          throw InputError(
            "the checkpoint was written with the postprocessor '" + name +
            "', which this run's Postprocess/List of postprocessors lacks: "
            "resume with the List of postprocessors of the checkpoint.");
        }
    for (auto &[name, p] : postprocessors)
      p->load_state(state.get_string(entry_name(name)));
  }

  template <int dim>
  std::vector<std::string>
  Postprocessors<dim>::column_names() const
  {
    std::vector<std::string> names;
    for (const auto &[name, p] : postprocessors)
      for (const auto &n : p->column_names())
        names.push_back(n);
    return names;
  }

  template <int dim>
  std::vector<double>
  Postprocessors<dim>::values(const SimulationState<dim> &state) const
  {
    std::vector<double> v;
    for (const auto &[name, p] : postprocessors)
      for (const double x : p->values(state))
        v.push_back(x);
    return v;
  }

  template class Postprocessors<1>;
  template class Postprocessors<2>;
  template class Postprocessors<3>;
} // namespace impm
