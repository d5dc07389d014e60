// Text, bzip2, atomic writes and PLY mesh export: everything that needs no PCL.
#include <bzlib.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>

#include "sightline/io/point_cloud_io.h"

namespace sightline::io {

using core::ErrorCode;
using core::make_error;

CloudFormat format_from_path(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".pcd") return CloudFormat::kPcd;
  if (ext == ".ply") return CloudFormat::kPly;
  if (ext == ".bz2") return CloudFormat::kTextBz2;
  return CloudFormat::kText;
}

core::Result<std::string> read_file(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return make_error(ErrorCode::kIo, path.string() + ": no such file");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return make_error(ErrorCode::kIo, path.string() + ": " + ec.message());
  if (size > max_bytes) {
    return make_error(ErrorCode::kLimitExceeded, path.string() + ": file of " +
                                                     std::to_string(size) + " bytes exceeds " +
                                                     std::to_string(max_bytes));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return make_error(ErrorCode::kIo, path.string() + ": cannot open: " + std::strerror(errno));
  std::string data(static_cast<std::size_t>(size), '\0');
  in.read(data.data(), static_cast<std::streamsize>(size));
  if (in.gcount() != static_cast<std::streamsize>(size)) {
    return make_error(ErrorCode::kIo, path.string() + ": short read");
  }
  return data;
}

core::Result<std::string> read_bz2_file(const std::filesystem::path& path,
                                        std::uintmax_t max_output_bytes) {
  auto compressed = read_file(path, max_output_bytes);
  if (!compressed) return compressed.error();
  const std::string& in = *compressed;
  if (in.empty()) return make_error(ErrorCode::kIo, path.string() + ": empty bzip2 file");
  std::string out;
  std::size_t offset = 0;
  char buffer[1 << 16];
  // One bzip2 stream after another (pbzip2 and cat'ed files have several).
  while (offset < in.size()) {
    bz_stream strm{};
    if (BZ2_bzDecompressInit(&strm, 0, 0) != BZ_OK) {
      return make_error(ErrorCode::kIo, path.string() + ": cannot initialise bzip2");
    }
    strm.next_in = const_cast<char*>(in.data() + offset);
    strm.avail_in = static_cast<unsigned>(std::min<std::size_t>(in.size() - offset, UINT32_MAX));
    int rc = BZ_OK;
    while (rc == BZ_OK) {
      strm.next_out = buffer;
      strm.avail_out = sizeof(buffer);
      rc = BZ2_bzDecompress(&strm);
      if (rc != BZ_OK && rc != BZ_STREAM_END) break;
      out.append(buffer, sizeof(buffer) - strm.avail_out);
      if (out.size() > max_output_bytes) {
        BZ2_bzDecompressEnd(&strm);
        return make_error(ErrorCode::kLimitExceeded,
                          path.string() + ": decompressed data exceeds " +
                              std::to_string(max_output_bytes) + " bytes");
      }
      if (rc == BZ_OK && strm.avail_in == 0 && strm.avail_out != 0) {
        BZ2_bzDecompressEnd(&strm);
        return make_error(ErrorCode::kIo, path.string() + ": truncated bzip2 data");
      }
    }
    const std::size_t consumed = (in.size() - offset) - strm.avail_in;
    BZ2_bzDecompressEnd(&strm);
    if (rc != BZ_STREAM_END) {
      return make_error(ErrorCode::kIo,
                        path.string() + ": corrupt bzip2 data (code " + std::to_string(rc) + ")");
    }
    offset += consumed;
    if (consumed == 0) break;
  }
  return out;
}

core::Result<std::vector<core::Vec3f>> parse_xyz_text(std::string_view text,
                                                      std::string_view source,
                                                      std::size_t max_points) {
  std::vector<core::Vec3f> points;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  auto fail = [&](const std::string& what) {
    return make_error(ErrorCode::kParse,
                      std::string(source) + ":" + std::to_string(line_no) + ": " + what);
  };
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    std::size_t i = 0;
    auto skip_space = [&] {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == ',')) ++i;
    };
    skip_space();
    if (i == line.size() || line[i] == '#') continue;
    float xyz[3];
    for (int k = 0; k < 3; ++k) {
      skip_space();
      if (i == line.size()) return fail("expected 3 numbers (x y z), found " + std::to_string(k));
      const char* first = line.data() + i;
      const char* last = line.data() + line.size();
      if (*first == '+') ++first;  // from_chars rejects a leading '+'
      double v = 0.0;
      auto [ptr, ec] = std::from_chars(first, last, v);
      if (ec != std::errc() || (ptr != last && *ptr != ' ' && *ptr != '\t' && *ptr != ',')) {
        std::size_t tok_end = i;
        while (tok_end < line.size() && line[tok_end] != ' ' && line[tok_end] != '\t') ++tok_end;
        return fail("malformed number '" + std::string(line.substr(i, tok_end - i)) + "'");
      }
      xyz[k] = static_cast<float>(v);
      i = static_cast<std::size_t>(ptr - line.data());
    }
    if (points.size() >= max_points) {
      return fail("more than " + std::to_string(max_points) + " points");
    }
    points.emplace_back(xyz[0], xyz[1], xyz[2]);
  }
  return points;
}

core::Status write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    return make_error(ErrorCode::kIo,
                      path.string() + ": directory " + dir.string() + " does not exist");
  }
  const std::filesystem::path tmp =
      dir / ("." + path.filename().string() + ".tmp" + std::to_string(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      return make_error(ErrorCode::kIo, tmp.string() + ": cannot create: " + std::strerror(errno));
    }
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      out.close();
      std::filesystem::remove(tmp, ec);
      return make_error(ErrorCode::kIo, tmp.string() + ": write failed");
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    return make_error(ErrorCode::kIo,
                      path.string() + ": cannot rename into place: " + ec.message());
  }
  return core::Ok{};
}

core::Status save_ply_mesh(const std::filesystem::path& path,
                           const std::vector<core::Vec3>& vertices,
                           const std::vector<core::Triangle>& triangles,
                           const std::vector<Rgb>& colors) {
  if (!colors.empty() && colors.size() != vertices.size()) {
    return make_error(ErrorCode::kInvalidArgument, "save_ply_mesh: one colour per vertex needed");
  }
  for (const auto& t : triangles) {
    for (const std::int32_t v : t) {
      if (v < 0 || static_cast<std::size_t>(v) >= vertices.size()) {
        return make_error(ErrorCode::kInvalidArgument,
                          "save_ply_mesh: triangle index out of range");
      }
    }
  }
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by sightline\n";
  out += "element vertex " + std::to_string(vertices.size()) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += "element face " + std::to_string(triangles.size()) + "\n";
  out += "property list uchar int vertex_indices\nend_header\n";
  auto put = [&out](const auto& value) {
    char bytes[sizeof(value)];
    std::memcpy(bytes, &value, sizeof(value));
    out.append(bytes, sizeof(value));
  };
  static_assert(std::endian::native == std::endian::little, "PLY writer assumes little endian");
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) put(static_cast<float>(vertices[i][k]));
    const Rgb c = colors.empty() ? Rgb{} : colors[i];
    put(c.r);
    put(c.g);
    put(c.b);
  }
  for (const auto& t : triangles) {
    put(std::uint8_t{3});
    for (const std::int32_t v : t) put(v);
  }
  return write_file_atomically(path, out);
}

}  // namespace sightline::io
