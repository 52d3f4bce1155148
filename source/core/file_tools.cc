#include <deal.II/base/mpi.h>

#include <impm/core/exceptions.h>
#include <impm/core/file_tools.h>

#include <cstdio>
#include <fstream>

namespace impm
{
  void
  write_file_atomically(const std::string                         &path,
                        const std::function<void(std::ostream &)> &writer)
  {
    const std::string temporary = path + ".tmp";
    {
      std::ofstream out(temporary);
      if (!out)
        throw OutputError("cannot open " + temporary + " for writing");
      writer(out);
      out.flush();
      if (!out)
        throw OutputError("writing " + temporary + " failed");
    }
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
      throw OutputError("cannot rename " + temporary + " to " + path);
  }

  void
  collective_write(MPI_Comm comm, const std::function<void()> &writer)
  {
    std::string error;
    try
      {
        writer();
      }
    catch (const OutputError &e)
      {
        error = e.what();
      }
    std::string all;
    for (const auto &e : Utilities::MPI::all_gather(comm, error))
      if (!e.empty())
        all += (all.empty() ? "" : "; ") + e;
    if (!all.empty())
      throw OutputError(all);
  }
} // namespace impm
