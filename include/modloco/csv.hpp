#pragma once
/// CSV as modloco writes it (aggregate.csv, log.csv, metrics.csv, the gaits series): RFC 4180 fields, one
/// record a line, lines ended by LF (RFC 4180 says CRLF; every CSV reader takes LF, and the files stay as
/// they were).
#include <string>
#include <string_view>
#include <vector>

namespace modloco {

/// one field: as it is, or, when it holds a comma, a double quote, CR or LF, in double quotes with each
/// double quote doubled
std::string csv_field(std::string_view text);

/// one record: the fields through csv_field, joined by commas, and a line end
std::string csv_row(const std::vector<std::string>& fields);

}  // namespace modloco
