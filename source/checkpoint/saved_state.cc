#include <impm/checkpoint/saved_state.h>
#include <impm/core/exceptions.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace impm
{
  namespace
  {
    /// A value for a message, with 17 digits (a damaged entry may differ
    /// from a good one in the last).
    std::string
    format_number(const double v)
    {
      char buffer[32];
      std::snprintf(buffer, sizeof(buffer), "%.17g", v);
      return buffer;
    }
  } // namespace

  const std::vector<double> &
  SavedState::get_vector(const std::string &name) const
  {
    const auto it = numbers.find(name);
    if (it == numbers.end())
      throw InputError("the checkpoint " + source_folder + " lacks the entry <" +
                       name + ">.");
    return it->second;
  }

  double
  SavedState::get(const std::string &name) const
  {
    const auto &v = get_vector(name);
    if (v.size() != 1)
      throw InputError("the checkpoint " + source_folder + ": entry <" + name +
                       "> has " + std::to_string(v.size()) +
                       " values, not 1.");
    if (!std::isfinite(v[0]))
      throw InputError("the checkpoint " + source_folder + ": entry <" + name +
                       "> is not a finite number.");
    return v[0];
  }

  double
  SavedState::get_at_least(const std::string &name, const double lower) const
  {
    const double v = get(name);
    if (!(v >= lower))
      throw InputError("the checkpoint " + source_folder + ": entry <" + name +
                       "> = " + format_number(v) + " is below " +
                       format_number(lower) + ".");
    return v;
  }

  unsigned long long
  SavedState::get_count(const std::string       &name,
                        const unsigned long long largest) const
  {
    const double v = get(name);
    // Compared as doubles first: the cast of a negative or too large
    // value is undefined.
    const double limit = std::min(double(largest), 9007199254740992.);
    if (!(v >= 0) || v != std::floor(v) || !(v <= limit))
      throw InputError("the checkpoint " + source_folder + ": entry <" + name +
                       "> = " + format_number(v) +
                       " is not a count (a whole number from 0 to " +
                       format_number(limit) + ").");
    return static_cast<unsigned long long>(v);
  }

  const std::string &
  SavedState::get_string(const std::string &name) const
  {
    const auto it = strings.find(name);
    if (it == strings.end())
      throw InputError("the checkpoint " + source_folder + " lacks the entry <" +
                       name + ">.");
    return it->second;
  }

  std::string
  SavedState::serialize(const std::string &tag) const
  {
    std::ostringstream out;
    out << tag << '\n';
    char buffer[32];
    for (const auto &[name, values] : numbers)
      {
        out << "n " << name << ' ' << values.size();
        for (const double v : values)
          {
            std::snprintf(buffer, sizeof(buffer), " %.17g", v);
            out << buffer;
          }
        out << '\n';
      }
    for (const auto &[name, text] : strings)
      {
        std::string line = text;
        for (char &c : line) // one line each (archives are whitespace-split)
          if (c == '\n')
            c = ' ';
        out << "s " << name << ' ' << line << '\n';
      }
    out << "end\n";
    return out.str();
  }

  SavedState
  SavedState::deserialize(const std::string &text, const std::string &folder)
  {
    const std::string  file = folder + "/state.txt";
    SavedState         s(folder);
    std::istringstream in(text);
    std::string        line;
    std::getline(in, line); // the tag, checked by the caller
    unsigned int line_number = 1;
    bool ended = false;
    while (std::getline(in, line))
      {
        if (line == "end")
          {
            ended = true;
            break;
          }
        ++line_number;
        const auto bad = [&]() {
          return InputError("the checkpoint file " + file + ", line " +
                            std::to_string(line_number) +
                            " is not readable: <" + line.substr(0, 60) + ">");
        };
        if (line.size() < 3 || line[1] != ' ')
          throw bad();
        const auto        name_end = line.find(' ', 2);
        const std::string name     = line.substr(2, name_end - 2);
        if (line[0] == 's')
          s.strings[name] =
            name_end == std::string::npos ? "" : line.substr(name_end + 1);
        else if (line[0] == 'n' && name_end != std::string::npos)
          {
            const char *p   = line.c_str() + name_end + 1;
            char       *end = nullptr;
            // strtoul() would read "-5" as a huge count.
            if (*p < '0' || *p > '9')
              throw bad();
            const auto count = std::strtoul(p, &end, 10);
            std::vector<double> values;
            for (unsigned long i = 0; i < count; ++i)
              {
                p              = end;
                const double v = std::strtod(p, &end);
                if (end == p)
                  throw bad(); // fewer values than the count
                values.push_back(v);
              }
            for (; *end != '\0'; ++end)
              if (*end != ' ')
                throw bad(); // more values than the count, or other text
            s.numbers[name] = std::move(values);
          }
        else
          throw bad();
      }
    if (!ended)
      throw InputError("the checkpoint file " + file +
                       " is not complete: it lacks the final line <end>.");
    return s;
  }
} // namespace impm
