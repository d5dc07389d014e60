#include "sightline/api/dds_config.h"

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <system_error>

#ifndef SIGHTLINE_DDS_LOOPBACK_CONFIG
#error "SIGHTLINE_DDS_LOOPBACK_CONFIG must name deploy/cyclonedds/loopback.xml"
#endif

namespace sightline::api {

std::string_view default_dds_config_path() { return SIGHTLINE_DDS_LOOPBACK_CONFIG; }

core::Result<std::string> ensure_dds_config(std::string_view config_path) {
  // Serialises our own callers; setenv against other threads' getenv is the
  // caller's concern (call it before starting threads).
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);

  if (const char* current = std::getenv("CYCLONEDDS_URI"); current != nullptr && *current != '\0') {
    return std::string(current);
  }
  const std::string path(config_path.empty() ? default_dds_config_path() : config_path);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return core::make_error(core::ErrorCode::kIo,
                            "Cyclone DDS config " + path +
                                " not found; set CYCLONEDDS_URI or restore the file (refusing "
                                "Cyclone's all-interfaces default)");
  }
  const std::string uri = "file://" + std::filesystem::absolute(path, ec).string();
  if (ec)
    return core::make_error(core::ErrorCode::kIo, "cannot resolve " + path + ": " + ec.message());
  if (setenv("CYCLONEDDS_URI", uri.c_str(), 1) != 0) {
    return core::make_error(core::ErrorCode::kIo, "setenv(CYCLONEDDS_URI) failed");
  }
  return uri;
}

}  // namespace sightline::api
