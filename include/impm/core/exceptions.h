#pragma once

#include <stdexcept>
#include <string>

namespace impm
{
  /**
   * Bad input: an unreadable file, an unknown parameter, a value out of range
   * or inconsistent with others. The program exits with status 1.
   */
  class InputError : public std::runtime_error
  {
  public:
    using std::runtime_error::runtime_error;
  };

  /**
   * The run failed (non-finite values, a material point lost through a closed
   * boundary, ...). The program writes its last good state and exits with 2.
   */
  class RunFailure : public std::runtime_error
  {
  public:
    using std::runtime_error::runtime_error;
  };

  /**
   * Output could not be written. The program exits with status 3.
   */
  class OutputError : public std::runtime_error
  {
  public:
    using std::runtime_error::runtime_error;
  };

  /// Exit codes of doc/command_line.md.
  namespace ExitCode
  {
    constexpr int success      = 0;
    constexpr int bad_input    = 1;
    constexpr int run_failed   = 2;
    constexpr int output_error = 3;
  } // namespace ExitCode
} // namespace impm
