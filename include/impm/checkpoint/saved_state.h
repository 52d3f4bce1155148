#pragma once

#include <map>
#include <string>
#include <vector>

namespace impm
{
  /**
   * The scalar part of a checkpoint: numbers and strings by name. Every
   * component that carries state from step to step writes its own entries
   * with save(SavedState &) and reads them back with load(const SavedState &),
   * each under its own prefix ("time/step", "postprocessor/point
   * displacement"), so that a checkpoint is read by name, not by position
   * (doc/checkpoint.md). Numbers are written with 17 digits and read back
   * exactly.
   */
  class SavedState
  {
  public:
    /// The checkpoint folder a state was read from (for the messages).
    explicit SavedState(const std::string &source = "")
        : source_folder(source)
    {}

    const std::string &
    source() const
    {
      return source_folder;
    }

    void
    set(const std::string &name, const double value)
    {
      numbers[name] = {value};
    }
    void
    set(const std::string &name, const std::vector<double> &values)
    {
      numbers[name] = values;
    }
    void
    set_string(const std::string &name, const std::string &text)
    {
      strings[name] = text;
    }

    bool
    has(const std::string &name) const
    {
      return numbers.count(name) > 0 || strings.count(name) > 0;
    }

    /// The one value of @p name; InputError naming the file and the entry
    /// when it is missing, has another count or is not finite.
    double
    get(const std::string &name) const;
    /// get(), and at least @p lower (a time, a step size): InputError
    /// naming the folder and the entry otherwise.
    double
    get_at_least(const std::string &name, const double lower) const;
    /// A count (a step, a number of points or solves): a whole number >= 0
    /// that a double holds exactly (below 2^53) and that fits @p largest;
    /// InputError naming the folder and the entry otherwise. Without it, a
    /// value of -5 or 1e300 cast to an unsigned type wraps round or is
    /// undefined (doc/checkpoint.md, "What resume checks").
    unsigned long long
    get_count(const std::string &name,
              const unsigned long long largest =
                (1ULL << 53)) const;
    /// The values of @p name, unchecked (they may hold infinities and NaN
    /// on purpose: the smallest step before the first one, a statistics
    /// column of a failed run); InputError when missing.
    const std::vector<double> &
    get_vector(const std::string &name) const;
    /// The text of @p name; InputError when missing.
    const std::string &
    get_string(const std::string &name) const;

    /// The text form: a tag line, one `n name count values` or `s name text`
    /// line per entry, and `end`.
    std::string
    serialize(const std::string &tag) const;
    /// Parses serialize()'s text, read from the file state.txt of the
    /// checkpoint folder @p folder; InputError on an unreadable line.
    static SavedState
    deserialize(const std::string &text, const std::string &folder);

    std::map<std::string, std::vector<double>> numbers;
    std::map<std::string, std::string>         strings;

  private:
    std::string source_folder;
  };
} // namespace impm
