#include "server/static_files.hpp"

#include <algorithm>
#include <cctype>
#include <system_error>

#include "server/url.hpp"

namespace cocarry::server {
namespace {

namespace fs = std::filesystem;

StaticLookup refuse(int status, std::string reason) { return {status, {}, std::move(reason)}; }

bool inside(const fs::path& root, const fs::path& p) {
  auto [r, q] = std::mismatch(root.begin(), root.end(), p.begin(), p.end());
  return r == root.end();
}

// Canonical regular file inside the root, or a 404.
StaticLookup existing_file(const fs::path& root, const fs::path& candidate) {
  std::error_code ec;
  fs::path c = fs::canonical(candidate, ec);
  if (ec) return refuse(404, "no such file");
  if (!inside(root, c)) return refuse(404, "resolves outside the web root");
  if (fs::is_directory(c, ec)) {
    c = fs::canonical(c / "index.html", ec);
    if (ec) return refuse(404, "directory without index.html");
    if (!inside(root, c)) return refuse(404, "resolves outside the web root");
  }
  if (!fs::is_regular_file(c, ec)) return refuse(404, "not a regular file");
  return {200, c, {}};
}

}  // namespace

StaticLookup resolve_static_path(const fs::path& canonical_root, std::string_view target) {
  std::string_view path = target.substr(0, target.find_first_of("?#"));
  if (!path.starts_with('/')) return refuse(400, "target must start with '/'");
  if (path.find('\\') != std::string_view::npos) return refuse(400, "backslash in path");
  auto decoded = percent_decode(path);
  if (!decoded) return refuse(400, "malformed percent-encoding");
  const std::string& d = *decoded;
  for (unsigned char c : d) {
    if (c < 0x20 || c == 0x7f) return refuse(400, "control character in path");
    if (c == '\\') return refuse(400, "encoded backslash in path");
    // A '%' left after one decoding means double encoding ("%252e"): never needed here.
    if (c == '%') return refuse(400, "double percent-encoding");
  }

  fs::path relative;
  std::size_t start = 0;
  while (start <= d.size()) {
    const auto slash = d.find('/', start);
    const std::string_view seg =
        std::string_view(d).substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (seg == "." || seg == "..") return refuse(400, "dot segment in path");
    if (!seg.empty() && seg.front() == '.') return refuse(404, "hidden file");
    if (!seg.empty()) relative /= fs::path(seg);
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  if (relative.empty()) relative = "index.html";
  // Each segment is free of '/', so relative cannot be absolute; checked anyway.
  if (relative.is_absolute() || relative.has_root_name()) return refuse(400, "absolute path");
  return existing_file(canonical_root, canonical_root / relative);
}

std::string_view mime_type(std::string_view file_name) {
  const auto dot = file_name.rfind('.');
  if (dot == std::string_view::npos) return "application/octet-stream";
  std::string ext(file_name.substr(dot + 1));
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  struct Entry {
    std::string_view ext, type;
  };
  static constexpr Entry kTypes[] = {
      {"html", "text/html; charset=utf-8"},
      {"htm", "text/html; charset=utf-8"},
      {"css", "text/css; charset=utf-8"},
      {"js", "text/javascript; charset=utf-8"},
      {"mjs", "text/javascript; charset=utf-8"},
      {"json", "application/json"},
      {"map", "application/json"},
      {"txt", "text/plain; charset=utf-8"},
      {"md", "text/markdown; charset=utf-8"},
      {"csv", "text/csv; charset=utf-8"},
      {"xml", "application/xml"},
      {"svg", "image/svg+xml"},
      {"png", "image/png"},
      {"jpg", "image/jpeg"},
      {"jpeg", "image/jpeg"},
      {"gif", "image/gif"},
      {"webp", "image/webp"},
      {"ico", "image/vnd.microsoft.icon"},
      {"wasm", "application/wasm"},
      {"woff", "font/woff"},
      {"woff2", "font/woff2"},
      {"ttf", "font/ttf"},
      {"glb", "model/gltf-binary"},
      {"gltf", "model/gltf+json"},
      {"pdf", "application/pdf"},
  };
  for (const auto& e : kTypes) {
    if (e.ext == ext) return e.type;
  }
  return "application/octet-stream";
}

}  // namespace cocarry::server
