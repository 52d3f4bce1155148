// The runner of the deal.II-style .prm tests (tests/README.md): runs impm on
// the parameter file exactly as the executable does, then writes the file
// `output` that numdiff compares with NAME.output:
//   - the exit status and the error message (the test folder's path removed),
//   - the names of the files in the output directory,
//   - statistics.csv (and stability.csv) without the wall_time column, each
//   number written as
//     "mantissa e<exponent>" so that numdiff's tolerance acts relative to the
//     value; values below 1e-10 of their column's largest magnitude are 0
//     (round-off of quantities that are zero, e.g. a momentum at rest).
// It always returns 0: the expected exit status is part of the output.
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/application.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace
{
  std::string
  replace_all(std::string text, const std::string &from, const std::string &to)
  {
    for (std::size_t pos = 0;
         !from.empty() && (pos = text.find(from, pos)) != std::string::npos;)
      {
        text.replace(pos, from.size(), to);
        pos += to.size();
      }
    return text;
  }

  std::string
  format_number(const double value,
                const double column_scale,
                const bool   integer)
  {
    if (!std::isfinite(value))
      return value > 0 ? "inf" : (value < 0 ? "-inf" : "nan");
    if (integer)
      return std::to_string(static_cast<long long>(std::llround(value)));
    if (std::abs(value) < 1e-10 * column_scale || value == 0)
      return "0";
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "%.9e", value);
    std::string s = buffer;
    const auto  e = s.find('e');
    return s.substr(0, e) + " " + s.substr(e);
  }
} // namespace

namespace
{
  // Writes run/NAME (a CSV with one header line) as described above.
  void
  print_csv(const std::string &name, std::ostream &out)
  {
    std::ifstream statistics("run/" + name);
    if (!statistics)
      return;
    std::string header;
    std::getline(statistics, header);
    const std::vector<std::string> columns =
      dealii::Utilities::split_string_list(header);
    std::vector<std::vector<double>> rows;
    for (std::string line; std::getline(statistics, line);)
      rows.push_back(dealii::Utilities::string_to_double(
        dealii::Utilities::split_string_list(line)));
    std::vector<double> scale(columns.size(), 0.0);
    for (const auto &row : rows)
      for (unsigned int c = 0; c < row.size(); ++c)
        if (std::isfinite(row[c])) // an inf must not zero the rest
          scale[c] = std::max(scale[c], std::abs(row[c]));

    out << name << ":\n";
    bool first = true;
    for (unsigned int c = 0; c < columns.size(); ++c)
      if (columns[c] != "wall_time")
        {
          out << (first ? "" : ";") << columns[c];
          first = false;
        }
    out << '\n';
    for (const auto &row : rows)
      {
        first = true;
        for (unsigned int c = 0; c < row.size(); ++c)
          if (columns[c] != "wall_time")
            {
              const bool integer =
                columns[c] == "step" || columns[c].rfind("n_", 0) == 0;
              out << (first ? "" : "; ")
                  << format_number(row[c], scale[c], integer);
              first = false;
            }
        out << '\n';
      }
  }
} // namespace

int
main(int argc, char **argv)
{
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  if (argc < 2)
    {
      std::cerr << "usage: impm-test-runner PARAMETER_FILE [impm options]\n";
      return 1;
    }
  const std::string        prm_file  = argv[1];
  std::vector<std::string> arguments = {prm_file, "--output-directory", "run"};
  for (int i = 2; i < argc; ++i)
    arguments.push_back(argv[i]);

  const bool root =
    dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0;
  if (root)
    std::filesystem::remove_all("run");
  MPI_Barrier(MPI_COMM_WORLD);

  std::ostringstream progress, errors;
  const int          status =
    impm::run_application(arguments, MPI_COMM_WORLD, progress, errors);
  if (!root)
    return 0;

  std::ofstream out("output");
  out << "exit status: " << status << '\n';
  std::string       message = errors.str();
  const std::string folder =
    std::filesystem::path(prm_file).parent_path().string();
  if (!folder.empty())
    message = replace_all(message, folder + "/", "");
  out << message;

  // The files the run left (names only): outputs exist, no temporary is left.
  if (std::filesystem::is_directory("run"))
    {
      std::vector<std::string> files;
      for (const auto &entry : std::filesystem::directory_iterator("run"))
        files.push_back(entry.path().filename().string());
      std::sort(files.begin(), files.end());
      out << "files:";
      for (const auto &f : files)
        out << ' ' << f;
      out << '\n';
    }

  for (const char *name : {"statistics.csv", "stability.csv"})
    print_csv(name, out);
  return 0;
}
