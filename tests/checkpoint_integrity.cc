// Damaged checkpoints (doc/checkpoint.md, "Integrity"): resume checks every
// file against the checkpoint's manifest.txt before p4est, boost or deal.II
// reads a byte, falls back to checkpoint.prev/ when the newest one is
// damaged, and with both damaged throws an InputError that names the
// folders, the file and what is wrong. Before it did, p4est aborted on a
// truncated forest, the particle unpacking crashed on a damaged
// triangulation_variable.data, a damaged triangulation_fixed.data hung or
// was loaded as garbage, and a time of 1e300 in state.txt hung.
//
// An iMPM dam break (cell fields, hence triangulation_fixed.data, and points,
// hence triangulation_variable.data) runs to T1 with two checkpoints
// (checkpoint/ and checkpoint.prev/), kept as "pristine".
// 1. A copy resumed to T reads checkpoint/, warns of nothing, and equals
//    the uninterrupted run to T (bit for bit on one rank; 1e-13 of each
//    column on two, whose cells are repartitioned; doc/checkpoint.md).
//    A copy without checkpoint/ resumed to T is the "previous" result.
// 2. For each damage (a file truncated, bytes changed, a file deleted or
//    emptied, the manifest cut or missing, state.txt edited): the damaged
//    checkpoint/ resumes from checkpoint.prev/, the warning names the
//    folder and the file, and the statistics equal the "previous" result
//    bit for bit; with checkpoint.prev/ damaged the same way, the
//    InputError names both folders and the file.
// 3. The values of state.txt are checked even when the manifest matches
//    (it is rewritten for the edited state.txt): time nan, 1e300 (beyond
//    End time) or -1, step -5, 2.5 or 1e300 are InputErrors naming the
//    folder and the entry, and so is a count of cell fields that the
//    forest's data file does not hold (2 for iMPM's 3); the SavedState
//    getters on their own too.
// 4. A checkpoint of the format before the manifest (impm-checkpoint 2) is
//    an InputError that says so.
// The messages are printed with their numbers (sizes, checksums) masked:
// they depend on the rank count and on the round-off of the data.
// The mpirun=2 variant runs all of it on two ranks.
#include <impm/checkpoint/saved_state.h>
#include <impm/core/exceptions.h>

#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <regex>

#include "tests.h"

namespace fs = std::filesystem;

namespace
{
  const std::string dam_break = small_dam_break + R"(
subsection Postprocess
  set Output interval        = 0.02
  set Output format          = none
  set List of postprocessors = energy, front position, solver
end
)";

  // The run to T1 ends at step 15 (its last step cut to T1), after the
  // checkpoints of steps 8 and 12, which are on the uninterrupted run's
  // path (a checkpoint of the cut step would not be).
  const double       T1       = 0.11;
  const double       T        = 0.15;
  const unsigned int interval = 4;

  bool
  root()
  {
    return Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0;
  }

  std::string
  with(const double end_time, const bool resume)
  {
    return dam_break + "set End time = " + Utilities::to_string(end_time, 17) +
           "\nsubsection Checkpoint\n  set Interval = " +
           std::to_string(interval) +
           "\n  set Resume = " + (resume ? "true" : "false") + "\nend\n";
  }

  /// What a run gave: its statistics rows, the checkpoint folder it read
  /// (from the progress output), what it wrote to std::cerr (rank 0), or the
  /// message of the InputError it threw.
  struct Outcome
  {
    std::vector<std::vector<double>> rows;
    std::string                      read;
    std::string                      warnings;
    std::string                      error;
  };

  Outcome
  run(const std::string &prm, const std::string &folder)
  {
    Outcome            outcome;
    std::ostringstream progress, warnings;
    std::streambuf    *cerr_buffer = std::cerr.rdbuf(warnings.rdbuf());
    try
      {
        auto sim = make_simulator<2>(prm, folder, progress);
        sim->run();
        outcome.rows = sim->get_statistics().rows();
      }
    catch (const impm::InputError &e)
      {
        outcome.error = e.what();
      }
    std::cerr.rdbuf(cerr_buffer);
    outcome.warnings = warnings.str();
    const std::string &text = progress.str();
    const auto         from = text.find("resuming from ");
    if (from != std::string::npos)
      outcome.read = text.substr(from + 14, text.find(" at step", from) -
                                              from - 14);
    return outcome;
  }

  /// Largest |a - b| over the rows relative to each column's largest |a|,
  /// the wall time (column 'wall_time', found by value: it is the only one
  /// that differs between identical runs) excluded by the caller's choice of
  /// @p skip; infinity if the shapes differ.
  double
  difference(const std::vector<std::vector<double>> &a,
             const std::vector<std::vector<double>> &b,
             const unsigned int                      skip)
  {
    if (a.empty() || a.size() != b.size())
      return std::numeric_limits<double>::infinity();
    double worst = 0;
    for (unsigned int c = 0; c < a[0].size(); ++c)
      {
        if (c == skip)
          continue;
        double scale = 0, diff = 0;
        for (unsigned int r = 0; r < a.size(); ++r)
          {
            if (a[r].size() != b[r].size())
              return std::numeric_limits<double>::infinity();
            scale = std::max(scale, std::abs(a[r][c]));
            diff  = std::max(diff, std::abs(a[r][c] - b[r][c]));
          }
        worst = std::max(worst, scale > 0 ? diff / scale : diff);
      }
    return worst;
  }

  /// @p text with every number and every 8-digit hexadecimal checksum as
  /// '#'.
  std::string
  masked(const std::string &text)
  {
    return std::regex_replace(
      std::regex_replace(text, std::regex("\\b[0-9a-f]{8}\\b"), "#"),
      std::regex("[0-9]+(\\.[0-9]+)?(e[-+]?[0-9]+)?"),
      "#");
  }

  std::string
  read_file(const std::string &path)
  {
    std::ifstream     in(path, std::ios::binary);
    std::stringstream buffer;
    buffer << in.rdbuf();
    return buffer.str();
  }

  void
  write_file(const std::string &path, const std::string &text)
  {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  }

  /// Runs @p action on rank 0, then waits for it on all ranks.
  void
  on_root(const std::function<void()> &action)
  {
    if (root())
      action();
    MPI_Barrier(MPI_COMM_WORLD);
  }

  void
  copy_folder(const std::string &from, const std::string &to)
  {
    on_root([&]() {
      fs::remove_all(to);
      fs::copy(from, to, fs::copy_options::recursive);
    });
  }

  std::string
  hex(const unsigned long crc)
  {
    char buffer[16];
    std::snprintf(buffer, sizeof(buffer), "%08lx", crc & 0xffffffffUL);
    return buffer;
  }

  unsigned long
  crc_of(const std::string &text)
  {
    return crc32(crc32(0L, Z_NULL, 0),
                 reinterpret_cast<const Bytef *>(text.data()),
                 static_cast<uInt>(text.size()));
  }

  /// Rewrites the manifest of @p folder for its present files, as
  /// Checkpoint::write() makes it: a damage that keeps the manifest
  /// consistent (an edited state.txt whose values are then checked).
  void
  rewrite_manifest(const std::string &folder)
  {
    std::istringstream lines(read_file(folder + "/manifest.txt"));
    std::string        line, text;
    std::getline(lines, line);
    text = line + "\n";
    while (std::getline(lines, line) && line.rfind("end ", 0) != 0)
      {
        const std::string name = line.substr(0, line.find(' '));
        const std::string data = read_file(folder + "/" + name);
        text += name + " " + std::to_string(data.size()) + " " +
                hex(crc_of(data)) + "\n";
      }
    write_file(folder + "/manifest.txt",
               text + "end " + hex(crc_of(text)) + "\n");
  }

  /// Replaces the line of the entry @p name in @p folder's state.txt.
  void
  set_state_line(const std::string &folder,
                 const std::string &name,
                 const std::string &replacement)
  {
    std::istringstream lines(read_file(folder + "/state.txt"));
    std::string        line, text;
    while (std::getline(lines, line))
      text += (line.rfind("n " + name + " ", 0) == 0 ? replacement : line) +
              "\n";
    write_file(folder + "/state.txt", text);
  }

  /// Changes 2 % of the bytes of @p path (a fixed pseudo-random choice).
  void
  scramble(const std::string &path)
  {
    std::string   data  = read_file(path);
    unsigned long state = 12345;
    for (std::size_t i = 0; i < data.size() / 50; ++i)
      {
        state = state * 6364136223846793005UL + 1442695040888963407UL;
        data[(state >> 33) % data.size()] ^= char(1 + (state >> 20) % 255);
      }
    write_file(path, data);
  }

  void
  truncate_to(const std::string &path, const double fraction)
  {
    const std::string data = read_file(path);
    write_file(path, data.substr(0, std::size_t(fraction * data.size())));
  }

  struct Damage
  {
    std::string                                    name;
    std::string                                    file; // the file named
    std::function<void(const std::string &folder)> apply;
  };

  std::vector<Damage>
  damages()
  {
    return {
      {"triangulation truncated to half",
       "triangulation",
       [](const std::string &f) { truncate_to(f + "/triangulation", 0.5); }},
      {"triangulation with 2 % of its bytes changed",
       "triangulation",
       [](const std::string &f) { scramble(f + "/triangulation"); }},
      {"triangulation_fixed.data with 2 % of its bytes changed",
       "triangulation_fixed.data",
       [](const std::string &f) { scramble(f + "/triangulation_fixed.data"); }},
      {"triangulation_fixed.data truncated to half",
       "triangulation_fixed.data",
       [](const std::string &f) {
         truncate_to(f + "/triangulation_fixed.data", 0.5);
       }},
      {"triangulation_variable.data emptied",
       "triangulation_variable.data",
       [](const std::string &f) {
         truncate_to(f + "/triangulation_variable.data", 0);
       }},
      {"triangulation_variable.data with 2 % of its bytes changed",
       "triangulation_variable.data",
       [](const std::string &f) {
         scramble(f + "/triangulation_variable.data");
       }},
      {"triangulation.info deleted",
       "triangulation.info",
       [](const std::string &f) { fs::remove(f + "/triangulation.info"); }},
      {"triangulation.info emptied",
       "triangulation.info",
       [](const std::string &f) { write_file(f + "/triangulation.info", ""); }},
      {"state.txt with time nan",
       "state.txt",
       [](const std::string &f) { set_state_line(f, "time", "n time 1 nan"); }},
      {"state.txt with step -5",
       "state.txt",
       [](const std::string &f) { set_state_line(f, "step", "n step 1 -5"); }},
      {"state.txt without its last line",
       "state.txt",
       [](const std::string &f) {
         const std::string text = read_file(f + "/state.txt");
         write_file(f + "/state.txt", text.substr(0, text.size() - 4));
       }},
      {"manifest.txt deleted",
       "manifest.txt",
       [](const std::string &f) { fs::remove(f + "/manifest.txt"); }},
      {"manifest.txt without its line of state.txt",
       "manifest.txt",
       [](const std::string &f) {
         std::istringstream lines(read_file(f + "/manifest.txt"));
         std::string        line, text;
         while (std::getline(lines, line))
           if (line.rfind("state.txt ", 0) != 0)
             text += line + "\n";
         write_file(f + "/manifest.txt", text);
       }},
    };
  }

  /// The column of the wall time, which differs between identical runs.
  unsigned int
  wall_time_column(const std::string &folder)
  {
    std::string header;
    if (root())
      {
        std::ifstream in(folder + "/statistics.csv");
        std::getline(in, header);
      }
    header = Utilities::MPI::broadcast(MPI_COMM_WORLD, header, 0);
    const auto columns = Utilities::split_string_list(header, ',');
    for (unsigned int c = 0; c < columns.size(); ++c)
      if (columns[c] == "wall_time")
        return c;
    return columns.size();
  }
} // namespace

int
main(int argc, char **argv)
{
  Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  initlog();
  const bool two_ranks = Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) > 1;

  on_root([]() { // the folders of an earlier run
    for (const std::string folder :
         {"reference", "pristine", "intact", "previous", "values", "old"})
      fs::remove_all(folder);
    for (unsigned int i = 0; i < damages().size(); ++i)
      fs::remove_all("case" + std::to_string(i));
  });

  // The checkpoints, and the runs they are compared with.
  const Outcome reference = run(with(T, false), "reference");
  const Outcome first = run(with(T1, false), "pristine");
  deallog << "reference: " << reference.rows.back().at(1)
          << " steps to t = " << T << "; pristine: "
          << first.rows.back().at(1) << " steps to t = " << T1
          << ", checkpoints every " << interval << std::endl;
  const unsigned int wall = wall_time_column("reference");
  on_root([]() { fs::remove_all("pristine/checkpoint.tmp"); });
  deallog << "pristine has checkpoint/ and checkpoint.prev/ with a manifest: "
          << yes_no(fs::exists("pristine/checkpoint/manifest.txt") &&
                    fs::exists("pristine/checkpoint.prev/manifest.txt"))
          << std::endl;
  if (root())
    {
      std::istringstream lines(read_file("pristine/checkpoint/manifest.txt"));
      for (std::string line; std::getline(lines, line);)
        deallog << "manifest.txt: " << masked(line) << std::endl;
      for (const std::string sub : {"checkpoint", "checkpoint.prev"})
        {
          std::istringstream state(read_file("pristine/" + sub + "/state.txt"));
          for (std::string line; std::getline(state, line);)
            if (line.rfind("n step ", 0) == 0)
              deallog << "pristine/" << sub << ": " << line << std::endl;
        }
    }

  copy_folder("pristine", "intact");
  const Outcome intact = run(with(T, true), "intact");
  deallog << "intact: read " << intact.read << ", warnings <"
          << intact.warnings << ">" << std::endl;
  const double bound = two_ranks ? 1e-13 : 0.;
  deallog << "intact: equals the uninterrupted run (bit for bit on one rank, "
             "to 1e-13 on two): "
          << yes_no(difference(reference.rows, intact.rows, wall) <= bound)
          << std::endl;

  copy_folder("pristine", "previous");
  on_root([]() { fs::remove_all("previous/checkpoint"); });
  const Outcome previous = run(with(T, true), "previous");
  deallog << "previous: read " << previous.read << ", "
          << previous.rows.size() << " statistics rows" << std::endl;

  // Damage to checkpoint/, then to both.
  unsigned int n = 0;
  for (const auto &damage : damages())
    {
      deallog.push(damage.name);
      const std::string folder = "case" + std::to_string(n++);
      copy_folder("pristine", folder);
      on_root([&]() { damage.apply(folder + "/checkpoint"); });
      const Outcome newest = run(with(T, true), folder);
      deallog << "read " << newest.read << ", warning names "
              << damage.file << ": "
              << yes_no(newest.warnings.find(folder + "/checkpoint: ") !=
                          std::string::npos &&
                        newest.warnings.find(damage.file) !=
                          std::string::npos)
              << std::endl;
      {
        std::istringstream lines(newest.warnings);
        for (std::string line; std::getline(lines, line);)
          if (line.rfind("impm:", 0) == 0)
            deallog << masked(line) << std::endl;
      }
      deallog << "equals the resume from checkpoint.prev/ bit for bit: "
              << yes_no(newest.error.empty() &&
                        difference(previous.rows, newest.rows, wall) == 0)
              << std::endl;

      // The resumed run wrote new checkpoints; damage both of the pristine.
      copy_folder("pristine", folder);
      on_root([&]() {
        damage.apply(folder + "/checkpoint");
        damage.apply(folder + "/checkpoint.prev");
      });
      const Outcome both = run(with(T, true), folder);
      deallog << "both damaged: InputError naming both folders and "
              << damage.file << ": "
              << yes_no(both.error.find(folder + "/checkpoint: ") !=
                          std::string::npos &&
                        both.error.find(folder + "/checkpoint.prev: ") !=
                          std::string::npos &&
                        both.error.find(damage.file) != std::string::npos)
              << std::endl;
      deallog << masked(both.error) << std::endl;
      deallog.pop();
    }

  // Values that pass the manifest (rewritten for them) but not the checks.
  deallog.push("values");
  for (const auto &[name, line] :
       std::vector<std::pair<std::string, std::string>>{
         {"time", "n time 1 nan"},
         {"time", "n time 1 1e300"},
         {"time", "n time 1 -1"},
         {"step", "n step 1 -5"},
         {"step", "n step 1 2.5"},
         {"step", "n step 1 1e300"},
         {"n_removed", "n n_removed 1 inf"},
         {"n_cell_fields", "n n_cell_fields 1 -5"},
         {"n_cell_fields", "n n_cell_fields 1 2"},
         {"dt", "n dt 2 0.01 0.02"}})
    {
      const std::string folder = "values";
      copy_folder("pristine", folder);
      on_root([&]() {
        for (const std::string sub : {"/checkpoint", "/checkpoint.prev"})
          {
            set_state_line(folder + sub, name, line);
            rewrite_manifest(folder + sub);
          }
      });
      const Outcome outcome = run(with(T, true), folder);
      deallog << line << ": " << outcome.error << std::endl;
    }
  deallog.pop();

  // The getters on their own.
  deallog.push("getters");
  {
    const impm::SavedState s = impm::SavedState::deserialize(
      "impm-checkpoint 3\nn a 1 nan\nn b 1 -5\nn c 1 2.5\nn d 1 1e300\n"
      "n e 1 7\nn f 2 1 2\nn g 1 inf\nend\n",
      "folder");
    const auto show = [](const std::function<std::string()> &f) {
      try
        {
          deallog << f() << std::endl;
        }
      catch (const impm::InputError &e)
        {
          deallog << e.what() << std::endl;
        }
    };
    for (const std::string name : {"a", "b", "c", "d", "e", "f", "g", "h"})
      {
        show([&]() { return "get " + Utilities::to_string(s.get(name)); });
        show([&]() {
          return "get_count " + std::to_string(s.get_count(name));
        });
      }
    show([&]() {
      return "get_count(e, 5) " + std::to_string(s.get_count("e", 5));
    });
    show([&]() {
      return "get_at_least(b, 0) " +
             Utilities::to_string(s.get_at_least("b", 0.));
    });
    for (const std::string text :
         {"impm-checkpoint 3\nn a -1 2\nend\n",
          "impm-checkpoint 3\nn a 2 1\nend\n",
          "impm-checkpoint 3\nn a 1 1 2\nend\n",
          "impm-checkpoint 3\nn a 1 1x\nend\n",
          "impm-checkpoint 3\nn a 1 1\n"})
      show([&]() {
        impm::SavedState::deserialize(text, "folder");
        return std::string("readable");
      });
  }
  deallog.pop();

  // The format before the manifest.
  deallog.push("old format");
  {
    const std::string folder = "old";
    copy_folder("pristine", folder);
    on_root([&]() {
      for (const std::string sub : {"/checkpoint", "/checkpoint.prev"})
        {
          fs::remove(folder + sub + "/manifest.txt");
          std::string text = read_file(folder + sub + "/state.txt");
          text.replace(0, text.find('\n'), "impm-checkpoint 2");
          write_file(folder + sub + "/state.txt", text);
        }
    });
    deallog << run(with(T, true), folder).error << std::endl;
  }
  deallog.pop();
}
