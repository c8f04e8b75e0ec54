#pragma once
// The parsers of the analyses' named options (rim cells, cell tensor,
// neighbour relation, orientation, angle unit and direction): a name from a
// fixed list, or an error that lists the names.
#include <initializer_list>
#include <string>
#include <utility>

#include "cellfield/io/error.hpp"

namespace cellfield::analysis::detail {

// The value named `name` among `choices`; otherwise Error "unknown WHAT 'NAME'
// (expected a, b or c)", the names in the order given.
template <class E>
E parse_choice(const std::string& name, const std::string& what,
               std::initializer_list<std::pair<const char*, E>> choices) {
  std::string list;
  std::size_t i = 0;
  for (const auto& [n, e] : choices) {
    if (name == n) return e;
    list += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + std::string(n);
    ++i;
  }
  throw Error("unknown " + what + " '" + name + "' (expected " + list + ")");
}

}  // namespace cellfield::analysis::detail
