#include <impm/checkpoint/saved_state.h>
#include <impm/core/exceptions.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace impm
{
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
    while (std::getline(in, line) && line != "end")
      {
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
            const char *p     = line.c_str() + name_end + 1;
            char       *end   = nullptr;
            const auto  count = std::strtoul(p, &end, 10);
            if (end == p)
              throw bad();
            std::vector<double> values;
            for (unsigned long i = 0; i < count; ++i)
              {
                p              = end;
                const double v = std::strtod(p, &end);
                if (end == p)
                  throw bad();
                values.push_back(v);
              }
            s.numbers[name] = std::move(values);
          }
        else
          throw bad();
      }
    return s;
  }
} // namespace impm
