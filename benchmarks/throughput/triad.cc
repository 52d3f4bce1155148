// A STREAM-like memory bandwidth measurement (issue 21, item 1): every MPI
// rank runs the same kernel on arrays of its own, in lockstep (a barrier
// before each repetition), so that 1 and 2 ranks measure what one core and
// both cores together can move, as impm's ranks do.
//
// Kernels (bytes counted per element as STREAM does, without the read a
// store's write-allocate adds):
//   triad    a[i] = b[i] + s c[i]   24 B (32 with write-allocate): GB/s
//   read     sum += a[i] b[i] c[i]  24 B, reads only (as P2G mostly reads)
//   compute  multiply-adds on registers, no memory: Gflop/s (do the cores
//            slow each other down without memory traffic?)
//   latency  a dependent chain of loads in random order over a third of
//            the bytes (at most 128 MB): ns per load (the indirect accesses
//            of the particle handler and the nodal vectors are of this kind)
// The values are those of all ranks together (a repetition lasts as long as
// its slowest rank; the best of the repetitions).
//
// Usage: triad BYTES_PER_RANK [REPETITIONS]. BYTES_PER_RANK is the three
// arrays together. Prints one line per kernel on rank 0:
//   kernel bytes_per_rank ranks best_seconds value
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

namespace
{
  double
  now()
  {
    return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
  }
} // namespace

int
main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);
  int rank = 0, n_ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &n_ranks);
  if (argc < 2)
    {
      if (rank == 0)
        std::fprintf(stderr, "usage: triad BYTES_PER_RANK [REPETITIONS]\n");
      MPI_Abort(MPI_COMM_WORLD, 1);
    }
  const double bytes = std::atof(argv[1]);
  const std::size_t n =
    std::max<std::size_t>(1024, static_cast<std::size_t>(bytes / 24));
  // Small arrays repeat the kernel so that one repetition lasts ~10 ms.
  const std::size_t inner =
    std::max<std::size_t>(1, static_cast<std::size_t>(4e7 / (3 * n)));
  int repetitions = argc > 2 ? std::atoi(argv[2]) : 0;
  if (repetitions <= 0)
    repetitions = 20;

  // First touch by the rank that uses the memory.
  std::unique_ptr<double[]> a(new double[n]), b(new double[n]),
    c(new double[n]);
  for (std::size_t i = 0; i < n; ++i)
    {
      a[i] = 1.0;
      b[i] = 2.0;
      c[i] = 0.5;
    }

  // A random cyclic permutation (Sattolo) for the latency kernel, over a
  // third of the bytes (the size of one array) up to 128 MB.
  std::vector<std::size_t> chain(std::min<std::size_t>(n, 1u << 24));
  for (std::size_t i = 0; i < chain.size(); ++i)
    chain[i] = i;
  unsigned long long state = 88172645463325252ull + rank;
  for (std::size_t i = chain.size() - 1; i > 0; --i)
    {
      state ^= state << 13;
      state ^= state >> 7;
      state ^= state << 17;
      std::swap(chain[i], chain[state % i]);
    }

  const std::size_t latency_loads = std::min<std::size_t>(n / 8, 1u << 20);
  const double      s             = 1e-9;
  double       sink = 0;
  for (const char *kernel : {"triad", "read", "compute", "latency"})
    {
      const bool triad = kernel[0] == 't';
      double     best  = 1e300;
      for (int r = 0; r < repetitions + 1; ++r) // the first one warms up
        {
          MPI_Barrier(MPI_COMM_WORLD);
          const double start = now();
          for (std::size_t k = 0; k < inner; ++k)
            if (triad)
              {
                double *__restrict__ pa       = a.get();
                const double *__restrict__ pb = b.get();
                const double *__restrict__ pc = c.get();
                for (std::size_t i = 0; i < n; ++i)
                  pa[i] = pb[i] + s * pc[i];
              }
            else if (kernel[0] == 'r')
              {
                // Eight sums, so that the adds do not wait on each other.
                const double *__restrict__ pa = a.get();
                const double *__restrict__ pb = b.get();
                const double *__restrict__ pc = c.get();
                double sum[8]                 = {};
                std::size_t i                 = 0;
                for (; i + 8 <= n; i += 8)
                  for (unsigned int j = 0; j < 8; ++j)
                    sum[j] += pa[i + j] * pb[i + j] * pc[i + j];
                for (; i < n; ++i)
                  sum[0] += pa[i] * pb[i] * pc[i];
                for (unsigned int j = 0; j < 8; ++j)
                  sink += sum[j];
              }
            else if (kernel[0] == 'c')
              {
                // Arithmetic on registers only: 16 independent chains of
                // multiply-adds, n of them per repetition.
                double x[16];
                for (unsigned int j = 0; j < 16; ++j)
                  x[j] = 1.0 + 1e-3 * j;
                for (std::size_t i = 0; i < n; i += 16)
                  for (unsigned int j = 0; j < 16; ++j)
                    x[j] = x[j] * 0.999999 + 1e-7;
                for (unsigned int j = 0; j < 16; ++j)
                  sink += x[j];
              }
            else
              {
                // A dependent chain of loads in a random cyclic order: the
                // memory latency.
                std::size_t j = 0;
                for (std::size_t i = 0; i < latency_loads; ++i)
                  j = chain[j];
                sink += j;
              }
          double seconds = now() - start;
          // The repetition lasts as long as its slowest rank.
          MPI_Allreduce(
            MPI_IN_PLACE, &seconds, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
          if (r > 0)
            best = std::min(best, seconds);
        }
      // GB/s of all ranks (triad, read); Gflop/s of all ranks (compute: a
      // multiply-add is 2); ns per load (latency).
      const double work  = static_cast<double>(n) * inner;
      const double value = kernel[0] == 'c' ? 2.0 * work * n_ranks / best / 1e9 :
                           kernel[0] == 'l' ? best / (latency_loads * inner) * 1e9 :
                                              24.0 * work * n_ranks / best / 1e9;
      if (rank == 0)
        std::printf("%s %.0f %d %.6g %.4g\n",
                    kernel,
                    24.0 * n,
                    n_ranks,
                    best,
                    value);
    }
  // Keeps the read kernel's sum alive.
  if (sink == 12345.6789)
    std::printf("%g\n", sink);
  MPI_Finalize();
}
