#include "sightline/server/static_files.h"

#include <array>
#include <fstream>
#include <iterator>
#include <optional>
#include <system_error>
#include <utility>

namespace sightline::server {
namespace {

namespace fs = std::filesystem;

struct FileType {
  std::string_view extension;
  std::string_view content_type;
};

constexpr std::array<FileType, 9> kTypes{{
    {".html", "text/html; charset=utf-8"},
    {".js", "text/javascript; charset=utf-8"},
    {".mjs", "text/javascript; charset=utf-8"},
    {".css", "text/css; charset=utf-8"},
    {".json", "application/json"},
    {".svg", "image/svg+xml"},
    {".png", "image/png"},
    {".ico", "image/x-icon"},
    {".wasm", "application/wasm"},
}};

std::optional<std::string_view> content_type_of(std::string_view path) {
  for (const auto& t : kTypes) {
    if (path.size() > t.extension.size() &&
        path.substr(path.size() - t.extension.size()) == t.extension) {
      return t.content_type;
    }
  }
  return std::nullopt;
}

std::string_view path_of(std::string_view target) {
  return target.substr(0, target.find_first_of("?#"));
}

// A relative path of plain segments: [A-Za-z0-9._-]+, none starting with
// '.', no empty segment. Everything else (escapes, "..", hidden files,
// backslashes, NUL) is refused before the file system sees it.
bool plain_relative(std::string_view rel) {
  if (rel.empty() || rel.size() > 512) return false;
  bool segment_start = true;
  for (char c : rel) {
    if (c == '/') {
      if (segment_start) return false;  // empty segment
      segment_start = true;
      continue;
    }
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok || (segment_start && c == '.')) return false;
    segment_start = false;
  }
  return !segment_start;
}

bool starts_with(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

// The directory and the path under it that a request path maps to.
std::optional<std::pair<fs::path, std::string>> resolve(const fs::path& root,
                                                        std::string_view path) {
  if (path == "/" || path == "/index.html") return std::pair{root, std::string("index.html")};
  if (starts_with(path, "/src/")) return std::pair{root / "src", std::string(path.substr(5))};
  constexpr std::string_view kThree = "/vendor/three/";
  if (starts_with(path, kThree)) {
    const std::string_view rel = path.substr(kThree.size());
    if (!starts_with(rel, "build/") && !starts_with(rel, "examples/jsm/")) return std::nullopt;
    return std::pair{root / "node_modules" / "three", std::string(rel)};
  }
  return std::nullopt;
}

HttpResponse not_found(std::string_view path) {
  return error_response(404, "not_found", "no such file: " + std::string(path));
}

}  // namespace

core::Result<StaticFiles> StaticFiles::open(const StaticFilesOptions& options) {
  std::error_code ec;
  fs::path root = fs::canonical(options.root, ec);
  if (ec || !fs::is_regular_file(root / "index.html", ec)) {
    return core::Error{core::ErrorCode::kNotFound,
                       "web root '" + options.root.string() + "' has no index.html"};
  }
  if (options.max_file_bytes == 0) {
    return core::Error{core::ErrorCode::kInvalidArgument, "max_file_bytes must be positive"};
  }
  return StaticFiles(std::move(root), options.max_file_bytes);
}

bool StaticFiles::serves(std::string_view target) {
  const std::string_view path = path_of(target);
  return path == "/" || path == "/index.html" || path == "/favicon.ico" ||
         starts_with(path, "/src/") || starts_with(path, "/vendor/");
}

bool StaticFiles::has_three() const {
  std::error_code ec;
  return fs::is_regular_file(root_ / "node_modules" / "three" / "build" / "three.module.js", ec);
}

HttpResponse StaticFiles::handle(const HttpRequest& request) const {
  const std::string_view path = path_of(request.target);
  if (request.method != "GET") {
    HttpResponse r = error_response(405, "method_not_allowed", "use GET");
    r.allow = "GET";
    return r;
  }
  auto where = resolve(root_, path);
  if (!where || !plain_relative(where->second)) return not_found(path);
  const auto type = content_type_of(where->second);
  if (!type) return not_found(path);

  std::error_code ec;
  const fs::path dir = fs::canonical(where->first, ec);
  if (ec) return not_found(path);
  const fs::path file = fs::canonical(dir / where->second, ec);
  if (ec || !fs::is_regular_file(file, ec)) return not_found(path);
  // Under its directory, also after symlinks.
  const auto rel = file.lexically_relative(dir);
  if (rel.empty() || *rel.begin() == "..") return not_found(path);
  const auto size = fs::file_size(file, ec);
  if (ec || size > max_file_bytes_) return not_found(path);

  std::ifstream in(file, std::ios::binary);
  std::string body(static_cast<std::size_t>(size), '\0');
  if (!in.read(body.data(), static_cast<std::streamsize>(size))) {
    return error_response(500, "io_error", "cannot read " + std::string(path));
  }
  HttpResponse r;
  r.content_type = std::string(*type);
  r.body = std::move(body);
  r.cacheable = false;
  r.cache_control = "no-cache";
  return r;
}

}  // namespace sightline::server
