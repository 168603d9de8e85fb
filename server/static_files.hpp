#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace cocarry::server {

struct StaticLookup {
  int status = 404;            ///< 200 when file is set; else 400 (hostile or malformed) or 404
  std::filesystem::path file;  ///< canonical path of a regular file inside the root
  std::string reason;          ///< why it was refused, for the problem detail and the log
};

/// Maps a request target ("/js/app.js?v=2") to a file under canonical_root (which must
/// be canonical: see std::filesystem::canonical). Refuses with 400 anything that could
/// name a file outside the root: "." or ".." segments, backslashes, NUL and control
/// characters, malformed or double percent-encoding, targets not starting with '/'.
/// Refuses with 404 missing files, hidden files (a segment starting with '.'), and
/// any path whose canonical form (symlinks resolved) lies outside the root. A
/// directory maps to its index.html.
StaticLookup resolve_static_path(const std::filesystem::path& canonical_root, std::string_view target);

/// Content-Type for a file name by its extension; application/octet-stream when unknown.
std::string_view mime_type(std::string_view file_name);

}  // namespace cocarry::server
