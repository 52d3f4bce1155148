#include <deal.II/base/mpi.h>

#include <impm/core/stop_signal.h>

#include <csignal>

namespace impm
{
  namespace StopSignal
  {
    namespace
    {
      volatile std::sig_atomic_t received = 0;

      extern "C" void
      handle(int signal)
      {
        received = signal;
        // The next one of this kind stops the process at once.
        std::signal(signal, SIG_DFL);
      }
    } // namespace

    void
    install()
    {
      for (const int signal : {SIGTERM, SIGINT})
        {
          const auto previous = std::signal(signal, handle);
          if (previous == SIG_IGN)
            std::signal(signal, SIG_IGN);
        }
    }

    bool
    requested(const MPI_Comm communicator)
    {
      return dealii::Utilities::MPI::logical_or(received != 0, communicator);
    }

    std::string
    name()
    {
      switch (received)
        {
          case SIGTERM:
            return "SIGTERM";
          case SIGINT:
            return "SIGINT";
          default:
            return "a signal";
        }
    }
  } // namespace StopSignal
} // namespace impm
