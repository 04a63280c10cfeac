#pragma once
// Private to the library (not installed): config parsing pieces that other parts of the library
// reuse on their own TOML tables, e.g. the fit command's per-experiment `input = {...}` tables.
// Keeps toml++ out of the public headers.

#include <filesystem>
#include <string>
#include <toml++/toml.h>

#include "tcpfinger/params/input.hpp"

namespace tcpfinger::detail {

/// Reads an [input]-style table (quantity, type, value, file, ...) with exactly the checks of
/// ParseConfig's [input]. `key_prefix` names the keys in messages ("fit.experiment[0].input");
/// `source` is the config file (for messages; relative CSV paths are resolved beside it).
/// Throws InputError "<source>:<line>:<col>: <key_prefix>.<key>: ...". The range checks of
/// FindViolation (e.g. a force profile >= 0) are the caller's: validate the resulting Config.
InputSpec ReadInputTable(const toml::table& table, const std::string& key_prefix,
                         const std::filesystem::path& source);

}  // namespace tcpfinger::detail
