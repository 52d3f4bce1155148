// What a checkpoint keeps of the output (doc/checkpoint.md).
#include <deal.II/base/utilities.h>

#include <impm/core/exceptions.h>
#include <impm/postprocess/output_writer.h>

namespace impm
{
  namespace
  {
    std::string
    join(const std::vector<std::string> &words, const char separator)
    {
      std::string text;
      for (unsigned int i = 0; i < words.size(); ++i)
        text += (i ? std::string(1, separator) : std::string()) + words[i];
      return text;
    }
  } // namespace

  void
  StatisticsFile::save(SavedState &state) const
  {
    state.set_string("statistics_columns", join(column_names, ','));
    std::vector<double> flat;
    for (const auto &row : table)
      flat.insert(flat.end(), row.begin(), row.end());
    state.set("statistics_rows", flat);
    state.set("statistics_n_rows", double(table.size()));
  }

  void
  StatisticsFile::load(const SavedState &state)
  {
    const std::string columns = join(column_names, ',');
    const std::string saved   = state.has("statistics_columns") ?
                                  state.get_string("statistics_columns") :
                                  "";
    if (saved != columns)
      throw InputError("the checkpoint " + state.source() +
                       " has the statistics columns <" + saved +
                       ">, this run <" + columns +
                       ">: resume with the same Postprocess/List of "
                       "postprocessors.");
    // The rows up to the checkpoint; those the interrupted run wrote after
    // it are dropped.
    const auto        &flat      = state.get_vector("statistics_rows");
    const unsigned int n_columns = column_names.size();
    std::vector<std::vector<double>> rows;
    for (unsigned int i = 0; i + n_columns <= flat.size(); i += n_columns)
      rows.emplace_back(flat.begin() + i, flat.begin() + i + n_columns);
    set_rows(rows);
  }

  template <int dim>
  void
  OutputWriter<dim>::save(SavedState &state) const
  {
    state.set("output_counter", double(counter));
    std::vector<double>      times;
    std::vector<std::string> particle_files, grid_files;
    for (unsigned int i = 0; i < particle_records.size(); ++i)
      {
        times.push_back(particle_records[i].first);
        particle_files.push_back(particle_records[i].second);
        grid_files.push_back(grid_records[i].second);
      }
    state.set("output_record_times", times);
    state.set_string("output_particle_files", join(particle_files, ' '));
    state.set_string("output_grid_files", join(grid_files, ' '));
  }

  template <int dim>
  void
  OutputWriter<dim>::load(const SavedState &state)
  {
    counter          = state.get("output_counter");
    const auto times = state.has("output_record_times") ?
                         state.get_vector("output_record_times") :
                         std::vector<double>();
    const auto particle_files = Utilities::split_string_list(
      state.has("output_particle_files") ?
        state.get_string("output_particle_files") :
        "",
      ' ');
    const auto grid_files = Utilities::split_string_list(
      state.has("output_grid_files") ? state.get_string("output_grid_files") :
                                       "",
      ' ');
    particle_records.clear();
    grid_records.clear();
    for (unsigned int i = 0; i < times.size() && i < particle_files.size() &&
                             i < grid_files.size();
         ++i)
      {
        particle_records.emplace_back(times[i], particle_files[i]);
        grid_records.emplace_back(times[i], grid_files[i]);
      }
  }

#define IMPM_INSTANTIATE(dim)                                          \
  template void OutputWriter<dim>::save(SavedState &) const;           \
  template void OutputWriter<dim>::load(const SavedState &);
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
