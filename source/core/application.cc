#include <deal.II/base/mpi.h>
#include <deal.II/base/parameter_handler.h>

#include <impm/core/application.h>
#include <impm/core/stop_signal.h>
#include <impm/core/exceptions.h>
#include <impm/core/failure_agreement.h>
#include <impm/core/parameter_tools.h>
#include <impm/core/simulator.h>
#include <impm/core/version.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace impm
{
  namespace
  {
    /// Seconds a rank that caught an exception waits for the others to
    /// catch one too (a failure found by all ranks reaches them within the
    /// same step) before it takes its failure for its own.
    constexpr double failure_patience = 30;

    const char *usage = "usage: impm PARAMETER_FILE [--set "
                        "'Subsection/Name=value']... [--output-directory DIR]\n"
                        "       impm --print-parameters\n"
                        "       impm --version\n";

    struct CommandLine
    {
      std::string              parameter_file;
      std::vector<std::string> overrides;
      std::string              output_directory;
      bool                     print_parameters = false;
      bool                     version          = false;
      bool                     help             = false;
    };

    CommandLine
    parse_command_line(const std::vector<std::string> &arguments)
    {
      CommandLine line;
      for (unsigned int i = 0; i < arguments.size(); ++i)
        {
          const std::string &a     = arguments[i];
          auto               value = [&](const std::string &option) {
            std::string v;
            if (a.compare(0, option.size() + 1, option + "=") == 0)
              v = a.substr(option.size() + 1);
            else if (i + 1 < arguments.size())
              v = arguments[++i];
            else
              throw InputError(option + " needs a value.\n" + usage);
            if (dealii::Utilities::trim(v).empty())
              throw InputError(option + " is given an empty value; it needs " +
                               (option == "--set" ?
                                  "'Subsection/Name=value'" :
                                  "the name of a directory") +
                               ".\n" + usage);
            return v;
          };
          if (a == "--print-parameters")
            line.print_parameters = true;
          else if (a == "--version")
            line.version = true;
          else if (a == "--help" || a == "-h")
            line.help = true;
          else if (a == "--set" || a.rfind("--set=", 0) == 0)
            line.overrides.push_back(value("--set"));
          else if (a == "--output-directory" ||
                   a.rfind("--output-directory=", 0) == 0)
            line.output_directory = value("--output-directory");
          else if (!a.empty() && a[0] == '-')
            throw InputError("unknown option " + a + "\n" + usage);
          else if (line.parameter_file.empty())
            line.parameter_file = a;
          else
            throw InputError("more than one parameter file: " +
                             line.parameter_file + " and " + a + "\n" + usage);
        }
      return line;
    }

    template <int dim>
    void
    run_dimension(const CommandLine &line,
                  MPI_Comm           communicator,
                  std::ostream      &out)
    {
      ParameterHandler prm;
      Simulator<dim>::declare_parameters(prm);
      try
        {
          prm.parse_input(line.parameter_file);
        }
      catch (const std::exception &exc)
        {
          throw InputError(parameter_error_message(exc));
        }
      for (const std::string &assignment : line.overrides)
        apply_override(prm, assignment);
      if (!line.output_directory.empty())
        prm.set("Output directory", line.output_directory);

      const std::string folder =
        std::filesystem::path(line.parameter_file).parent_path().string();
      // From here on SIGTERM and SIGINT stop the run after its step, with
      // its state written.
      StopSignal::install();
      Simulator<dim> simulator(prm,
                               folder.empty() ? "." : folder,
                               communicator,
                               out);
      simulator.run();
    }
  } // namespace

  int
  run_application(const std::vector<std::string> &arguments,
                  MPI_Comm                        communicator,
                  std::ostream                   &out,
                  std::ostream                   &err)
  {
    const unsigned int rank = dealii::Utilities::MPI::this_mpi_process(communicator);
    const unsigned int n_ranks =
      dealii::Utilities::MPI::n_mpi_processes(communicator);
    const bool root = rank == 0;
    // The ranks that caught an exception find out on a communicator of
    // their own whether all of them did (core/failure_agreement.h).
    struct FailureCommunicator
    {
      MPI_Comm comm;
      explicit FailureCommunicator(MPI_Comm c)
      {
        MPI_Comm_dup(c, &comm);
      }
      ~FailureCommunicator()
      {
        MPI_Comm_free(&comm);
      }
    } failure(communicator);
    // Rank 0 reports a failure that every rank found (the message and,
    // for a run failure, where the state went); a rank that failed alone
    // reports it itself and aborts the run, whose other ranks wait in a
    // collective call and can write no state.
    const auto report = [&](const int          code,
                            const std::string &message,
                            const std::string &state_note = "") {
      MPI_Request pending;
      if (n_ranks > 1 &&
          !all_ranks_arrive(failure.comm, failure_patience, pending))
        {
          err << "impm: rank " << rank << " of " << n_ranks << ": " << message
              << "\nimpm: the other ranks did not fail with it: the run is "
                 "aborted, and its last state is not written."
              << std::endl;
          MPI_Abort(communicator, code);
        }
      if (root)
        err << "impm: " << message << state_note << std::endl;
      return code;
    };
    try
      {
        const CommandLine line = parse_command_line(arguments);
        if (line.help)
          {
            if (root)
              out << usage;
            return ExitCode::success;
          }
        if (line.version)
          {
            if (root)
              out << "impm " << IMPM_VERSION << " (deal.II "
                  << IMPM_DEAL_II_VERSION << ")\n";
            return ExitCode::success;
          }
        if (line.print_parameters)
          {
            dealii::ParameterHandler prm;
            Simulator<2>::declare_parameters(prm);
            if (root)
              {
                out
                  << "# impm " << IMPM_VERSION
                  << ": every parameter with its default, pattern and "
                     "documentation.\n"
                  << "# Shown for Dimension = 2; lists of coordinates have "
                     "Dimension "
                     "components, and 3D adds the Front and Back boundaries.\n";
                prm.print_parameters(out, dealii::ParameterHandler::PRM);
              }
            return ExitCode::success;
          }
        if (line.parameter_file.empty())
          throw InputError(std::string("no parameter file given\n") + usage);

        // deal.II chooses the format by the extension and names neither
        // the file nor a directory given in its place.
        {
          namespace fs = std::filesystem;
          const std::string &name = line.parameter_file;
          std::error_code    error;
          const auto         status = fs::status(name, error);
          if (!fs::exists(status))
            throw InputError("the parameter file " + name +
                             " does not exist.");
          if (fs::is_directory(status))
            throw InputError("the parameter file " + name +
                             " is a directory; give a .prm, .json or .xml "
                             "file.");
          const std::string extension = fs::path(name).extension().string();
          if (extension != ".prm" && extension != ".json" &&
              extension != ".xml")
            throw InputError("the parameter file " + name + " has " +
                             (extension.empty() ?
                                std::string("no extension") :
                                "the extension " + extension) +
                             "; impm reads .prm, .json and .xml files.");
        }
        std::ifstream file(line.parameter_file);
        if (!file)
          throw InputError("cannot read the parameter file " +
                           line.parameter_file);
        std::stringstream buffer;
        buffer << file.rdbuf();
        const std::string text = buffer.str();

        std::string dimension = find_top_level_entry(text, "Dimension", "2");
        for (const std::string &assignment : line.overrides)
          if (assignment.rfind("Dimension=", 0) == 0 ||
              assignment.rfind("Dimension =", 0) == 0)
            dimension = dealii::Utilities::trim(
              assignment.substr(assignment.find('=') + 1));
        if (dimension == "1")
          run_dimension<1>(line, communicator, out);
        else if (dimension == "2")
          run_dimension<2>(line, communicator, out);
        else if (dimension == "3")
          run_dimension<3>(line, communicator, out);
        else
          throw InputError(line.parameter_file + ": Dimension = " + dimension +
                           " is not allowed: it must be 1, 2 or 3.");
        return ExitCode::success;
      }
    catch (const InputError &e)
      {
        return report(ExitCode::bad_input,
                      std::string("error in the input: ") + e.what());
      }
    catch (const RunFailure &e)
      {
        return report(ExitCode::run_failed,
                      std::string("the run failed: ") + e.what(),
                      "\nimpm: the last state was written to the output "
                      "directory.");
      }
    catch (const OutputError &e)
      {
        return report(ExitCode::output_error,
                      std::string("output could not be written: ") +
                        e.what());
      }
    catch (const std::exception &e)
      {
        return report(ExitCode::run_failed,
                      "the run failed with an internal error: " +
                        parameter_error_message(e));
      }
  }
} // namespace impm
