#include <deal.II/base/mpi.h>
#include <deal.II/base/utilities.h>

#include <deal.II/distributed/tria.h>

#include <impm/checkpoint/checkpoint.h>
#include <impm/core/exceptions.h>
#include <impm/core/parameter_tools.h>
#include <impm/core/phase_timer.h>
#include <impm/core/file_tools.h>
#include <impm/grid/cell_field_transfer.h>

#include <boost/archive/text_iarchive.hpp>
#include <boost/archive/text_oarchive.hpp>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace impm
{
  namespace
  {
    // 3: with manifest.txt (the sizes and checksums of the files); 4: the
    // cell fields by deal.II's CellDataTransfer; 5: impm's own HDF5 frames
    // (output/hdf5_frames instead of deal.II's XDMF entries).
    const char *const format_tag = "impm-checkpoint 5";

    /// The names of the checkpoint folders, newest first.
    const char *const folders[] = {"checkpoint", "checkpoint.prev"};

    /// Runs @p action on rank 0 and turns a failure into an exception of
    /// type E on every rank.
    template <typename E, typename F>
    void
    on_root(MPI_Comm comm, const F &action)
    {
      std::string error;
      if (Utilities::MPI::this_mpi_process(comm) == 0)
        try
          {
            action();
          }
        catch (const std::exception &e)
          {
            error = e.what();
            if (error.empty())
              error = "unknown error";
          }
      error = Utilities::MPI::broadcast(comm, error, 0);
      if (!error.empty())
        throw E(error);
    }

    /// The list of the files of a checkpoint with their sizes and
    /// checksums, written last (doc/checkpoint.md, "Integrity").
    const char *const manifest_name = "manifest.txt";

    /// The files every checkpoint has (the data files of the forest exist
    /// only when data is attached; the manifest lists them then).
    const char *const required_files[] = {"state.txt",
                                          "triangulation",
                                          "triangulation.info"};

    /// A manifest larger than this is not one (a checkpoint has a handful
    /// of files): it is not read into memory.
    constexpr std::uintmax_t largest_manifest = 1 << 16;

    struct FileSum
    {
      std::uintmax_t size = 0;
      unsigned long  crc  = 0;
    };

    /// The size and CRC-32 (zlib) of the file @p path; false when it
    /// cannot be read. CRC-32 detects every burst error up to 32 bits and
    /// a random change with probability 1 - 2^-32, at about 1 GB/s: a
    /// checkpoint of 3 MB is checked in a few ms.
    bool
    sum_file(const std::string &path, FileSum &sum)
    {
      std::ifstream in(path, std::ios::binary);
      if (!in)
        return false;
      std::vector<char> buffer(1 << 20);
      uLong             crc  = crc32(0L, Z_NULL, 0);
      std::uintmax_t    size = 0;
      while (in)
        {
          in.read(buffer.data(), buffer.size());
          const std::streamsize n = in.gcount();
          if (n > 0)
            {
              crc = crc32(crc,
                          reinterpret_cast<const Bytef *>(buffer.data()),
                          static_cast<uInt>(n));
              size += n;
            }
        }
      if (in.bad())
        return false;
      sum = {size, crc};
      return true;
    }

    unsigned long
    crc_of(const std::string &text)
    {
      return crc32(crc32(0L, Z_NULL, 0),
                   reinterpret_cast<const Bytef *>(text.data()),
                   static_cast<uInt>(text.size()));
    }

    std::string
    hex(const unsigned long crc)
    {
      char buffer[16];
      std::snprintf(buffer, sizeof(buffer), "%08lx", crc & 0xffffffffUL);
      return buffer;
    }

    /// The manifest of the files in @p folder: the format tag, one line
    /// `name size crc32` per file (sorted), and `end crc32` of the text
    /// before it, so that a manifest that lost lines is detected too.
    std::string
    make_manifest(const std::string &folder)
    {
      namespace fs = std::filesystem;
      std::vector<std::string> names;
      for (const auto &entry : fs::directory_iterator(folder))
        if (entry.is_regular_file() &&
            entry.path().filename().string() != manifest_name)
          names.push_back(entry.path().filename().string());
      std::sort(names.begin(), names.end());
      std::string text = std::string(format_tag) + "\n";
      for (const auto &name : names)
        {
          FileSum sum;
          if (!sum_file(folder + "/" + name, sum))
            throw OutputError("the checkpoint file " + folder + "/" + name +
                              " cannot be read back for its checksum.");
          text += name + " " + std::to_string(sum.size) + " " +
                  hex(sum.crc) + "\n";
        }
      return text + "end " + hex(crc_of(text)) + "\n";
    }

    /**
     * Why the checkpoint @p folder cannot be resumed, "" if it can: every
     * file its manifest lists is there with the listed size and checksum.
     * Only raw bytes are read (and the first line of state.txt, for the
     * message about an old format), so that no library (p4est, boost,
     * deal.II) sees a damaged file: p4est aborts or hangs on one, the
     * particle unpacking crashes (doc/checkpoint.md, "Integrity").
     */
    std::string
    check_folder(const std::string &folder)
    {
      namespace fs = std::filesystem;
      const std::string manifest = folder + "/" + manifest_name;
      std::error_code   error;
      if (!fs::is_regular_file(manifest, error))
        {
          // A checkpoint of an older impm has no manifest; its state.txt
          // starts with its format tag.
          std::ifstream state(folder + "/state.txt");
          std::string   tag;
          if (std::getline(state, tag) &&
              tag.rfind("impm-checkpoint ", 0) == 0 && tag != format_tag)
            return "it was written by an older version of impm (state.txt "
                   "has the format <" +
                   tag.substr(0, 40) + ">, this version reads <" +
                   format_tag + "> with a " + manifest_name +
                   "), which this version cannot resume";
          return "the file " + std::string(manifest_name) +
                 " is missing (the checkpoint is incomplete)";
        }
      const std::uintmax_t manifest_size = fs::file_size(manifest, error);
      if (error || manifest_size > largest_manifest)
        return "the file " + std::string(manifest_name) +
               " is not a manifest (" + std::to_string(manifest_size) +
               " bytes)";
      std::string text;
      {
        std::ifstream     in(manifest, std::ios::binary);
        std::stringstream buffer;
        buffer << in.rdbuf();
        text = buffer.str();
      }
      // The last line, `end crc32`, covers the text before it.
      const auto damaged_manifest = [&](const std::string &what) {
        return "the file " + std::string(manifest_name) + " is damaged (" +
               what + ")";
      };
      if (text.size() < 2 || text.back() != '\n')
        return damaged_manifest("it is empty or truncated");
      const auto last_start = text.rfind('\n', text.size() - 2);
      const std::string body =
        last_start == std::string::npos ? "" : text.substr(0, last_start + 1);
      const std::string last =
        text.substr(body.size(), text.size() - body.size() - 1);
      if (last.rfind("end ", 0) != 0)
        return damaged_manifest("it is truncated: its last line is not "
                                "<end checksum>");
      if (last.substr(4) != hex(crc_of(body)))
        return damaged_manifest("its own checksum differs: it was altered");

      std::istringstream lines(body);
      std::string        line;
      std::getline(lines, line);
      if (line != format_tag)
        return "it was written by another version of impm (format <" +
               line.substr(0, 40) + ">, this version reads <" + format_tag +
               ">), which this version cannot resume";
      std::set<std::string> listed;
      while (std::getline(lines, line))
        {
          std::istringstream fields(line);
          std::string        name, size_text, crc_text, rest;
          if (!(fields >> name >> size_text >> crc_text) || (fields >> rest) ||
              name.find('/') != std::string::npos || name == "." ||
              name == ".." ||
              size_text.find_first_not_of("0123456789") != std::string::npos)
            return damaged_manifest("the line <" + line.substr(0, 60) +
                                    "> is not <name size checksum>");
          listed.insert(name);
          const std::string    path = folder + "/" + name;
          const std::uintmax_t size = std::stoull(size_text);
          if (!fs::is_regular_file(path, error))
            return "the file " + name + " is missing";
          const std::uintmax_t actual = fs::file_size(path, error);
          if (error)
            return "the file " + name + " cannot be read";
          if (actual != size)
            return "the file " + name + " has " + std::to_string(actual) +
                   " bytes, the manifest lists " + std::to_string(size) +
                   (actual == 0 ? " (it is empty)" : "");
          FileSum sum;
          if (!sum_file(path, sum))
            return "the file " + name + " cannot be read";
          if (hex(sum.crc) != crc_text)
            return "the file " + name + " is damaged: its checksum (CRC-32) " +
                   hex(sum.crc) + " differs from the manifest's " + crc_text;
        }
      for (const char *name : required_files)
        if (listed.count(name) == 0)
          return damaged_manifest(std::string("it does not list ") + name);
      return "";
    }

    /// Runs @p action on every rank (a collective read) and turns an
    /// exception on any rank into an InputError on all that names
    /// @p file: a library's message alone ("input stream error",
    /// "Incompatible version") does not say which file is bad.
    template <typename F>
    void
    guarded_read(MPI_Comm comm, const std::string &file, const F &action)
    {
      std::string error;
      try
        {
          action();
        }
      catch (const std::exception &e)
        {
          // deal.II's message on one line, without its source location.
          error = parameter_error_message(e);
          if (error.empty())
            error = "unknown error";
        }
      catch (...)
        {
          error = "unknown error";
        }
      const unsigned int rank = Utilities::MPI::this_mpi_process(comm);
      const unsigned int n    = Utilities::MPI::n_mpi_processes(comm);
      const unsigned int first_failed =
        Utilities::MPI::min(error.empty() ? n : rank, comm);
      if (first_failed == n)
        return;
      const std::string reason =
        Utilities::MPI::broadcast(comm, error, first_failed);
      throw InputError("the checkpoint file " + file +
                       " is not readable: " + reason.substr(0, 200) +
                       " (its checksum matched the manifest: was it written "
                       "by another version of impm or deal.II?)");
    }

    /// The forest's fixed-size data file begins with deal.II's cumulative
    /// sizes of what each cell holds: its refinement status, then the data
    /// attached in the order of registration (here the cell fields alone;
    /// the points are variable-size data). An InputError unless the cell
    /// fields' entry holds @p n_fields fields.
    template <int dim>
    void
    check_fixed_data_size(const std::string  &folder,
                          const MPI_Comm      comm,
                          const unsigned int  n_fields)
    {
      const std::string file = folder + "/triangulation_fixed.data";
      std::array<unsigned int, 2> sizes{{0, 0}};
      if (Utilities::MPI::this_mpi_process(comm) == 0)
        {
          std::ifstream in(file, std::ios::binary);
          if (!in.read(reinterpret_cast<char *>(sizes.data()), sizeof(sizes)))
            sizes = {{0, 0}};
        }
      sizes = Utilities::MPI::broadcast(comm, sizes, 0);
      const std::size_t expected =
        CellFieldTransfer<dim>::bytes_per_cell(n_fields);
      if (sizes[1] < sizes[0] || sizes[1] - sizes[0] != expected)
        throw InputError("the checkpoint file " + file + " holds " +
                         std::to_string(sizes[1] - sizes[0]) +
                         " bytes of cell fields per cell, but state.txt has " +
                         std::to_string(n_fields) + " cell fields (" +
                         std::to_string(expected) + " bytes).");
    }
  } // namespace

  template <int dim>
  void
  Checkpoint<dim>::declare_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Checkpoint");
    prm.declare_entry(
      "Interval",
      "0",
      Patterns::Integer(0),
      "Write a checkpoint of the whole state every this many steps (0: "
      "none) to the folder checkpoint/ of the output directory, keeping the "
      "previous one as checkpoint.prev/. With checkpoints on, a run that "
      "fails writes the state at the start of the failed step. Dimension 2 "
      "and 3 only.");
    prm.declare_entry(
      "Resume",
      "false",
      Patterns::Bool(),
      "Continue from the newest complete checkpoint in the output directory "
      "(on any number of ranks) instead of seeding; statistics.csv and the "
      "PVD records continue from it. The run must have the Dimension, "
      "Method, grid and postprocessors of the checkpoint.");
    prm.leave_subsection();
  }

  template <int dim>
  void
  Checkpoint<dim>::parse_parameters(ParameterHandler &prm)
  {
    prm.enter_subsection("Checkpoint");
    interval                     = prm.get_integer("Interval");
    resume                       = prm.get_bool("Resume");
    const std::string interval_s = prm.get("Interval");
    prm.leave_subsection();
    // The serial 1D triangulation has no p4est save/load.
    if (dim == 1 && interval > 0)
      throw InputError("Checkpoint/Interval = " + interval_s +
                       " is not allowed with Dimension = 1: checkpoints "
                       "need the distributed grid of Dimension 2 and 3; "
                       "in 1D it must be 0.");
    if (dim == 1 && resume)
      throw InputError("Checkpoint/Resume = true is not allowed with "
                       "Dimension = 1 (there are no 1D checkpoints); in 1D "
                       "it must be false.");
  }

  template <int dim>
  void
  Checkpoint<dim>::write(const Contents      &contents,
                         BackgroundGrid<dim> &grid,
                         MaterialPoints<dim> &points,
                         const std::string   &directory)
  {
    const double   start        = wall_clock();
    const MPI_Comm comm         = grid.communicator;
    namespace fs                = std::filesystem;
    const std::string temporary = directory + "/checkpoint.tmp";
    const std::string current   = directory + "/" + folders[0];
    const std::string previous  = directory + "/" + folders[1];

    on_root<OutputError>(comm, [&]() {
      fs::remove_all(temporary);
      fs::create_directories(temporary);
    });

    auto *tria = dynamic_cast<parallel::distributed::Triangulation<dim> *>(
      &grid.get_triangulation());
    Assert(tria != nullptr, ExcInternalError());
    points.handler.prepare_for_serialization();
    const auto &fields = contents.cell_fields;
    CellFieldTransfer<dim> field_transfer(*tria);
    field_transfer.prepare_for_serialization(fields);
    tria->save(temporary + "/triangulation");

    // The handler's own counters (next free id, ...), boost-serialized as
    // ParticleHandler::deserialize() expects.
    std::ostringstream archive_text;
    {
      boost::archive::text_oarchive archive(archive_text);
      archive << points.handler;
    }
    SavedState with_archive = contents.state;
    with_archive.set("n_cell_fields", double(fields.size()));
    with_archive.set_string("particles", archive_text.str());
    const std::string text = with_archive.serialize(format_tag);

    on_root<OutputError>(comm, [&]() {
      write_file_atomically(temporary + "/state.txt", [&](std::ostream &out) {
        out << text;
      });
      // The manifest last: with it the checkpoint is complete. The forest
      // files are closed (MPI_File_close is collective) when save() returns.
      const std::string manifest = make_manifest(temporary);
      write_file_atomically(temporary + "/" + manifest_name,
                            [&](std::ostream &out) { out << manifest; });
      // Newest to current, the one before to previous; at every moment one
      // complete checkpoint exists.
      // (A damaged current one, which a resumed run did not read, is
      // dropped and the previous one kept. One this run wrote or resumed
      // from is not read again.)
      if (n_written > 0 || resumed_from == current ||
          check_folder(current).empty())
        {
          fs::remove_all(previous);
          fs::rename(current, previous);
        }
      else
        fs::remove_all(current);
      fs::rename(temporary, current);
    });

    if (Utilities::MPI::this_mpi_process(comm) == 0)
      {
        last_size = 0;
        for (const auto &entry : fs::directory_iterator(current))
          if (entry.is_regular_file())
            last_size += entry.file_size();
      }
    ++n_written;
    last_write_time = wall_clock() - start;
  }

  template <int dim>
  SavedState
  Checkpoint<dim>::read_state(const std::string &directory,
                              MPI_Comm           comm)
  {
    // Rank 0 checks the folders against their manifests before anything
    // reads them (doc/checkpoint.md, "Integrity"); the newest intact one
    // is used, and the others ranks are told which.
    std::string folder, text, error;
    skipped.clear();
    if (Utilities::MPI::this_mpi_process(comm) == 0)
      {
        namespace fs = std::filesystem;
        std::vector<std::string> problems;
        for (const char *name : folders)
          {
            const std::string path = directory + "/" + name;
            if (!fs::exists(path))
              continue;
            const std::string problem = check_folder(path);
            if (!problem.empty())
              {
                problems.push_back(path + ": " + problem);
                continue;
              }
            folder = path;
            std::ifstream     in(folder + "/state.txt");
            std::stringstream buffer;
            buffer << in.rdbuf();
            text = buffer.str();
            break;
          }
        skipped = problems;
        if (folder.empty() && problems.empty())
          error =
            "Checkpoint/Resume = true, but the output directory " + directory +
            " holds no complete checkpoint (checkpoint/ or checkpoint.prev/ "
            "with state.txt and triangulation); write one first with "
            "Checkpoint/Interval > 0 and Resume = false, or set Resume = "
            "false.";
        else if (folder.empty())
          {
            error = "Checkpoint/Resume = true, but no checkpoint in the "
                    "output directory " +
                    directory + " can be resumed: ";
            for (unsigned int i = 0; i < problems.size(); ++i)
              error += (i ? "; " : "") + problems[i];
            if (problems.size() == 1)
              error += std::string("; there is no ") +
                       (problems[0].rfind(directory + "/" + folders[0] + ":",
                                          0) == 0 ?
                          folders[1] :
                          folders[0]) +
                       "/";
            error += ". Set Resume = false to start afresh.";
          }
        else
          for (const auto &problem : problems)
            std::cerr << "impm: warning: the checkpoint " << problem
                      << "; resuming from the previous one, " << folder
                      << ", instead." << std::endl;
      }
    error = Utilities::MPI::broadcast(comm, error, 0);
    if (!error.empty())
      throw InputError(error);
    folder       = Utilities::MPI::broadcast(comm, folder, 0);
    text         = Utilities::MPI::broadcast(comm, text, 0);
    resumed_from = folder;
    return SavedState::deserialize(text, folder);
  }

  template <int dim>
  std::vector<std::vector<double>>
  Checkpoint<dim>::load_forest(BackgroundGrid<dim> &grid,
                               MaterialPoints<dim> &points,
                               CellTable<dim>      &cells,
                               const SavedState    &state,
                               const unsigned int   n_cell_fields)
  {
    // The caller cast the entry to unsigned int; it is checked here,
    // before the fields are allocated with it.
    if (state.get_count("n_cell_fields", 1000) != n_cell_fields)
      throw InputError("the checkpoint " + state.source() +
                       ": entry <n_cell_fields> is not readable.");
    // The forest on the coarse box, the points and cell fields with it.
    grid.create_triangulation(/*refine=*/false);
    points.initialize(grid);
    auto *tria = dynamic_cast<parallel::distributed::Triangulation<dim> *>(
      &grid.get_triangulation());
    Assert(tria != nullptr, ExcInternalError());
    // The files passed their checksums (read_state()); a library's
    // exception here still becomes an InputError naming the file.
    const MPI_Comm comm = grid.communicator;
    guarded_read(comm, resumed_from + "/triangulation", [&]() {
      tria->load(resumed_from + "/triangulation");
    });
    const std::string &archive_text = state.get_string("particles");
    guarded_read(comm,
                 resumed_from + "/state.txt (entry <particles>)",
                 [&]() {
                   std::istringstream            in(archive_text);
                   boost::archive::text_iarchive archive(in);
                   archive >> points.handler;
                 });
    guarded_read(comm, resumed_from + "/triangulation_variable.data", [&]() {
      points.handler.deserialize();
    });
    points.handler.update_cached_numbers();

    std::vector<std::vector<double>> fields(n_cell_fields);
    if (n_cell_fields > 0)
      {
        // The forest's fixed-size data must hold as many cell fields as
        // state.txt says (both pass their checksums, but the manifest may
        // have been rewritten): an InputError, not a read beyond a cell's
        // data.
        check_fixed_data_size<dim>(resumed_from, comm, n_cell_fields);
        CellFieldTransfer<dim> field_transfer(*tria);
        field_transfer.deserialize(fields);
        cells.update(grid);
        for (auto &field : fields)
          cells.exchange_to_ghosts(field);
      }
    grid.setup_dofs();
    return fields;
  }

  template class Checkpoint<1>;
  template class Checkpoint<2>;
  template class Checkpoint<3>;
} // namespace impm
