#include "pkmcal/framework/explicit_nominal.h"

#include <fmt/format.h>

namespace pkmcal {

bool HasExplicitGeometry(const ModelNode& nominal, std::string_view key,
                         std::initializer_list<std::string_view> symmetric) {
  if (!nominal.IsObject() || !nominal.Has(key)) return false;
  for (std::string_view parameter : symmetric) {
    if (nominal.Has(parameter)) {
      nominal.Child(parameter).Fail(fmt::format(
          "the nominal geometry is given twice: as the symmetric parameter '{}' and as '{}'; "
          "give one of the two",
          parameter, key));
    }
  }
  return true;
}

}  // namespace pkmcal
