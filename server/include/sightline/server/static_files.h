#pragma once

// The dashboard's files (issue 7), served by sightline-server beside the
// REST API: static ES modules from web/ and three.js from web/node_modules.
// Like RestApi, a pure function of a request (no sockets here).
//
//   /, /index.html        -> ROOT/index.html
//   /src/PATH             -> ROOT/src/PATH
//   /vendor/three/PATH    -> ROOT/node_modules/three/PATH, PATH under build/
//                            or examples/jsm/ only
//   /favicon.ico          -> 404 (the page embeds its icon; a browser's
//                            guess must not reach the API and its 401)
//
// Nothing else under ROOT is reachable (not package.json, not the rest of
// node_modules). Paths are checked before the file system sees them: only
// [A-Za-z0-9._-] segments, none starting with '.', no percent escapes; the
// resolved file must lie under its directory (no symlink escapes). Only
// known file types are served, each with its Content-Type; files larger
// than max_file_bytes get 404 (they are not the dashboard's). The files
// need no token: they hold no mission data, and the page asks for the
// token before it reads any.

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "sightline/core/result.h"
#include "sightline/server/rest_api.h"

namespace sightline::server {

struct StaticFilesOptions {
  /// The dashboard's directory (holding index.html).
  std::filesystem::path root;
  /// Largest file served, bytes.
  std::size_t max_file_bytes = std::size_t{32} << 20;
};

class StaticFiles {
 public:
  /// Errors: no ROOT/index.html (kNotFound); ROOT/node_modules/three
  /// missing is not an error here (see has_three()).
  static core::Result<StaticFiles> open(const StaticFilesOptions& options);

  /// Whether the request's path is one of the dashboard's (see above);
  /// other paths go to the REST API.
  static bool serves(std::string_view target);

  /// GET (and HEAD-less clients' GET only): 200 with the file, 404 when
  /// missing or not servable, 405 for other methods.
  HttpResponse handle(const HttpRequest& request) const;

  /// Whether three.js is installed (npm ci in web/).
  bool has_three() const;
  const std::filesystem::path& root() const { return root_; }

 private:
  StaticFiles(std::filesystem::path root, std::size_t max_file_bytes)
      : root_(std::move(root)), max_file_bytes_(max_file_bytes) {}
  std::filesystem::path root_;  ///< canonical
  std::size_t max_file_bytes_;
};

}  // namespace sightline::server
