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
    /// The file a state was read from (for the messages of get()).
    explicit SavedState(const std::string &source = "")
        : source(source)
    {}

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

    /// The file the state was read from ("" for one being written), for
    /// the messages of the components that check what they load.
    const std::string &
    file() const
    {
      return source;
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
    /// The values of @p name; InputError when missing.
    const std::vector<double> &
    get_vector(const std::string &name) const;
    /// The text of @p name; InputError when missing.
    const std::string &
    get_string(const std::string &name) const;

    /// The text form: a tag line, one `n name count values` or `s name text`
    /// line per entry, and `end`.
    std::string
    serialize(const std::string &tag) const;
    /// Parses serialize()'s text from @p file; InputError on an unreadable
    /// line.
    static SavedState
    deserialize(const std::string &text, const std::string &file);

    std::map<std::string, std::vector<double>> numbers;
    std::map<std::string, std::string>         strings;

  private:
    std::string source;
  };
} // namespace impm
