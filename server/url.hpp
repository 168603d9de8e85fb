#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>

namespace cocarry::server {

/// Decodes %XX escapes once (and '+' as a space when plus_as_space, for query
/// strings). Returns nothing for a malformed escape ("%", "%4", "%zz").
std::optional<std::string> percent_decode(std::string_view text, bool plus_as_space = false);

/// Splits "a=1&b=x%20y" into decoded pairs; a key without '=' maps to "". Returns
/// nothing when an escape is malformed. Repeated keys keep the last value.
std::optional<std::map<std::string, std::string>> parse_query(std::string_view query);

}  // namespace cocarry::server
