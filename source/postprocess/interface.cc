#include <impm/postprocess/interface.h>

#include <algorithm>
#include <iterator>

namespace impm
{
  namespace
  {
    /// The registry of one dimension. A function-local static: the static
    /// registrars of other files run before main() in an unspecified order,
    /// and this is constructed at the first registration, whichever it is.
    template <int dim>
    std::vector<PostprocessorInfo<dim>> &
    registry()
    {
      static std::vector<PostprocessorInfo<dim>> entries;
      return entries;
    }

    /// The listing order of the postprocessors of the first versions: the
    /// pattern of Postprocess/List of postprocessors, which deal.II prints
    /// in error messages for an unknown name, and doc/parameters.md give
    /// them in this order. It fixes the order only; a postprocessor not
    /// named here needs no line here and comes after these, by name.
    const char *const listing_order[] = {"energy",
                                         "point displacement",
                                         "error norm",
                                         "front position",
                                         "pressure probes",
                                         "surface height",
                                         "crater depth",
                                         "pressure statistics",
                                         "pressure error",
                                         "fluid statistics",
                                         "solver"};

    unsigned int
    listing_rank(const std::string &name)
    {
      const auto begin = std::begin(listing_order);
      const auto end   = std::end(listing_order);
      return std::find(begin, end, name) - begin;
    }
  } // namespace

  template <int dim>
  void
  register_postprocessor(
    const std::string                                          &name,
    const std::string                                          &description,
    const std::function<void(ParameterHandler &)>              &declare,
    const std::function<std::unique_ptr<Postprocessor<dim>>()> &create)
  {
    // Two plugins of one name would make the selection ambiguous; this is a
    // programming error, found when the library is loaded.
    for (const auto &info : registry<dim>())
      AssertThrow(info.name != name,
                  ExcMessage("two postprocessors are registered as '" + name +
                             "'"));
    AssertThrow(name.find_first_of(",|") == std::string::npos,
                ExcMessage("the postprocessor name '" + name +
                           "' must not contain ',' or '|' (the separators "
                           "of Postprocess/List of postprocessors)"));
    registry<dim>().push_back({name, description, declare, create});
  }

  template <int dim>
  std::vector<PostprocessorInfo<dim>>
  registered_postprocessors()
  {
    std::vector<PostprocessorInfo<dim>> sorted = registry<dim>();
    std::sort(sorted.begin(),
              sorted.end(),
              [](const PostprocessorInfo<dim> &a,
                 const PostprocessorInfo<dim> &b) {
                return std::make_pair(listing_rank(a.name), a.name) <
                       std::make_pair(listing_rank(b.name), b.name);
              });
    return sorted;
  }

#define IMPM_INSTANTIATE(dim)                                                \
  template void register_postprocessor<dim>(                                 \
    const std::string &,                                                     \
    const std::string &,                                                     \
    const std::function<void(ParameterHandler &)> &,                         \
    const std::function<std::unique_ptr<Postprocessor<dim>>()> &);           \
  template std::vector<PostprocessorInfo<dim>>                               \
  registered_postprocessors<dim>();
  IMPM_INSTANTIATE(1)
  IMPM_INSTANTIATE(2)
  IMPM_INSTANTIATE(3)
#undef IMPM_INSTANTIATE
} // namespace impm
