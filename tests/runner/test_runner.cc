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
//   - for each line `# command: COMMAND` of the parameter file, the command
//     run by the shell after the run (on rank 0, in the folder the runner
//     runs in, where run/ is), with
//     its output (stdout and stderr) and exit status: checks of files the
//     runner does not read itself, e.g. `h5dump -H run/grid_00000.h5`.
// It always returns 0: the expected exit status is part of the output.
#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <impm/core/application.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <sys/wait.h>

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
  // The columns a parameter file's line `# unprinted: a, b` names: values
  // at round-off level (a hydrostatic pressure error of 1e-8), asserted by
  // `# check:` bounds instead.
  std::vector<std::string>
  unprinted_columns(const std::string &prm_file)
  {
    std::ifstream prm(prm_file);
    for (std::string line; std::getline(prm, line);)
      if (line.rfind("# unprinted:", 0) == 0)
        return dealii::Utilities::split_string_list(line.substr(12));
    return {};
  }

  // Writes run/NAME (a CSV with one header line) as described above.
  void
  print_csv(const std::string              &name,
            std::ostream                   &out,
            const std::vector<std::string> &unprinted = {})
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
    const auto printed = [&](const unsigned int c) {
      return columns[c] != "wall_time" &&
             std::find(unprinted.begin(), unprinted.end(), columns[c]) ==
               unprinted.end();
    };
    for (unsigned int c = 0; c < columns.size(); ++c)
      if (printed(c))
        {
          out << (first ? "" : ";") << columns[c];
          first = false;
        }
    out << '\n';
    for (const auto &row : rows)
      {
        first = true;
        for (unsigned int c = 0; c < row.size(); ++c)
          if (printed(c))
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
  // The physics checks of the parameter file: lines
  //   # check: COLUMN at TIME|max|min|last in LOW HIGH
  // (max and min over the rows after t = 0)
  // print "check ...: yes" when the value of statistics.csv lies in
  // [LOW, HIGH], "no" otherwise (the bound, not the value, is the
  // assertion; the value itself is in the table).
  void
  print_checks(const std::string &prm_file, std::ostream &out)
  {
    std::ifstream prm(prm_file), statistics("run/statistics.csv");
    if (!prm || !statistics)
      return;
    std::string header;
    std::getline(statistics, header);
    const auto columns = dealii::Utilities::split_string_list(header);
    std::vector<std::vector<double>> rows;
    for (std::string line; std::getline(statistics, line);)
      rows.push_back(dealii::Utilities::string_to_double(
        dealii::Utilities::split_string_list(line)));
    for (std::string line; std::getline(prm, line);)
      {
        const std::string tag = "# check:";
        if (line.rfind(tag, 0) != 0)
          continue;
        std::istringstream words(line.substr(tag.size()));
        std::string        column, where, in;
        double             low = 0, high = 0;
        words >> column >> where;
        double at_time = 0;
        if (where == "at")
          words >> at_time;
        words >> in >> low >> high;
        const auto c =
          std::find(columns.begin(), columns.end(), column) - columns.begin();
        bool ok = !rows.empty() && c < static_cast<long>(columns.size());
        if (ok)
          {
            double value = rows.back()[c];
            if (where == "max" || where == "min") // over t > 0
              {
                for (const auto &row : rows)
                  if (row[0] > 0)
                    value = where == "max" ? std::max(value, row[c]) :
                                             std::min(value, row[c]);
              }
            else if (where == "at")
              {
                double best = 1e300;
                for (const auto &row : rows)
                  if (std::abs(row[0] - at_time) < best)
                    best = std::abs(row[0] - at_time), value = row[c];
              }
            ok = value >= low && value <= high;
          }
        out << "check " << column << ' ' << where;
        if (where == "at")
          out << ' ' << at_time;
        out << " in [" << low << ", " << high << "]: " << (ok ? "yes" : "no")
            << '\n';
      }
  }

  // The lines `# command: COMMAND` of the parameter file, each run by the
  // shell; prints the command, what it wrote to stdout and stderr, and its
  // exit status, so that a missing file or tool changes the output.
  void
  print_commands(const std::string &prm_file, std::ostream &out)
  {
    std::ifstream prm(prm_file);
    for (std::string line; std::getline(prm, line);)
      {
        const std::string tag = "# command:";
        if (line.rfind(tag, 0) != 0)
          continue;
        const std::string command =
          dealii::Utilities::trim(line.substr(tag.size()));
        const std::string captured = "command_output";
        const int         status =
          std::system(("(" + command + ") > " + captured + " 2>&1").c_str());
        out << "command: " << command << '\n';
        // Read whole first: streaming an empty file would set failbit on out.
        std::ifstream      result(captured);
        std::ostringstream text;
        text << result.rdbuf();
        out << text.str();
        if (!text.str().empty() && text.str().back() != '\n')
          out << '\n';
        out << "command exit status: "
            << (WIFEXITED(status) ? WEXITSTATUS(status) : -1) << '\n';
        std::filesystem::remove(captured);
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

  print_checks(prm_file, out);
  for (const char *name : {"statistics.csv", "stability.csv"})
    print_csv(name, out, unprinted_columns(prm_file));
  print_commands(prm_file, out);
  return 0;
}
