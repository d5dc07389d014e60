#include "sightline/sim/mesh_io.h"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fcntl.h>
#include <unistd.h>
#include <assimp/DefaultLogger.hpp>
#include <assimp/Importer.hpp>
#include <assimp/Logger.hpp>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace sightline::sim {

namespace {

using core::ErrorCode;

constexpr std::size_t kMaxIndexCount = 2147483647u;  // int32 triangle indices
constexpr std::size_t kMaxLoggedErrors = 4;
constexpr std::size_t kMaxLoggedLength = 300;

core::Error file_error(ErrorCode code, const std::filesystem::path& path, const std::string& what) {
  return core::make_error(code, path.string() + ": " + what);
}

core::Error option_error(const std::string& field, const std::string& what) {
  return core::make_error(ErrorCode::kInvalidArgument, "MeshLoadOptions." + field + " " + what);
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// assimp logs through one process-wide logger. This one drops everything but
// errors and keeps those per thread, so that a failed import can report them
// and nothing reaches stdout or stderr.
std::vector<std::string>& thread_log() {
  thread_local std::vector<std::string> log;
  return log;
}

class CapturingLogger final : public Assimp::Logger {
 public:
  bool attachStream(Assimp::LogStream*, unsigned int) override { return false; }
  bool detachStream(Assimp::LogStream*, unsigned int) override { return false; }

 protected:
  void OnDebug(const char*) override {}
  void OnVerboseDebug(const char*) override {}
  void OnInfo(const char*) override {}
  void OnWarn(const char*) override {}
  void OnError(const char* message) override {
    std::vector<std::string>& log = thread_log();
    if (log.size() < kMaxLoggedErrors && message != nullptr) {
      log.emplace_back(message, std::min(std::strlen(message), kMaxLoggedLength));
    }
  }
};

void install_logger_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    // Respect a logger the application installed itself.
    if (Assimp::DefaultLogger::isNullLogger()) Assimp::DefaultLogger::set(new CapturingLogger());
  });
}

std::string logged_errors() {
  std::string out;
  for (const std::string& line : thread_log()) out += "; " + line;
  return out;
}

// Rotation taking the named axis of a file onto +z (a proper rotation).
Eigen::Matrix3d up_to_z(char axis) {
  Eigen::Matrix3d r;
  switch (axis) {
    case 'x':  // (x, y, z) -> (-y, -z, x)
      r << 0, -1, 0, 0, 0, -1, 1, 0, 0;
      break;
    case 'y':  // (x, y, z) -> (x, -z, y)
      r << 1, 0, 0, 0, 0, -1, 0, 1, 0;
      break;
    default:
      r.setIdentity();
  }
  return r;
}

Eigen::Matrix4d to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d e;
  e << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return e;
}

// Flattens every node's meshes, each under its accumulated node transform,
// into `out`. Returns an error for broken references or exceeded limits.
std::optional<core::Error> flatten(const aiScene& scene, const std::filesystem::path& path,
                                   const MeshLoadOptions& options, core::TriangleMesh& out) {
  struct Item {
    const aiNode* node;
    Eigen::Matrix4d to_root;
    int depth;
  };
  constexpr int kMaxDepth = 10'000;
  std::vector<Item> stack;
  if (scene.mRootNode != nullptr)
    stack.push_back({scene.mRootNode, Eigen::Matrix4d::Identity(), 0});
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    if (item.depth > kMaxDepth) {
      return file_error(ErrorCode::kParse, path, "scene graph deeper than 10000 nodes");
    }
    const Eigen::Matrix4d m = item.to_root * to_eigen(item.node->mTransformation);
    for (unsigned int k = 0; k < item.node->mNumMeshes; ++k) {
      const unsigned int mi = item.node->mMeshes[k];
      if (mi >= scene.mNumMeshes || scene.mMeshes[mi] == nullptr) {
        return file_error(ErrorCode::kParse, path, "a node refers to a missing mesh");
      }
      const aiMesh& mesh = *scene.mMeshes[mi];
      if (mesh.mNumVertices > 0 && mesh.mVertices == nullptr) {
        return file_error(ErrorCode::kParse, path, "a mesh has no vertex array");
      }
      if (out.vertices.size() + mesh.mNumVertices > options.max_vertices) {
        return file_error(
            ErrorCode::kLimitExceeded, path,
            "more than max_vertices = " + std::to_string(options.max_vertices) + " vertices");
      }
      const auto base = static_cast<std::int32_t>(out.vertices.size());
      for (unsigned int v = 0; v < mesh.mNumVertices; ++v) {
        const aiVector3D& p = mesh.mVertices[v];
        const Eigen::Vector4d q = m * Eigen::Vector4d(p.x, p.y, p.z, 1.0);
        out.vertices.emplace_back(q.x(), q.y(), q.z());
      }
      for (unsigned int f = 0; f < mesh.mNumFaces; ++f) {
        const aiFace& face = mesh.mFaces[f];
        if (face.mNumIndices != 3 || face.mIndices == nullptr) continue;  // points, lines
        core::Triangle t;
        for (int c = 0; c < 3; ++c) {
          if (face.mIndices[c] >= mesh.mNumVertices) {
            return file_error(ErrorCode::kParse, path,
                              "a face refers to vertex " + std::to_string(face.mIndices[c]) +
                                  " of a mesh with " + std::to_string(mesh.mNumVertices));
          }
          t[static_cast<std::size_t>(c)] = base + static_cast<std::int32_t>(face.mIndices[c]);
        }
        if (out.triangles.size() >= options.max_triangles) {
          return file_error(
              ErrorCode::kLimitExceeded, path,
              "more than max_triangles = " + std::to_string(options.max_triangles) + " triangles");
        }
        out.triangles.push_back(t);
      }
    }
    for (unsigned int c = 0; c < item.node->mNumChildren; ++c) {
      if (item.node->mChildren[c] != nullptr) {
        stack.push_back({item.node->mChildren[c], m, item.depth + 1});
      }
    }
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------
// PLY reader. assimp 5.2's PLY importer hangs on a truncated header and reads
// out of bounds on a truncated binary body, so PLY is parsed here: ascii and
// binary of either byte order, every scalar type, any extra elements and
// properties (skipped), polygons fanned into triangles.
// ---------------------------------------------------------------------------

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::optional<PlyType> ply_type(const std::string& name) {
  if (name == "char" || name == "int8") return PlyType::kInt8;
  if (name == "uchar" || name == "uint8") return PlyType::kUint8;
  if (name == "short" || name == "int16") return PlyType::kInt16;
  if (name == "ushort" || name == "uint16") return PlyType::kUint16;
  if (name == "int" || name == "int32") return PlyType::kInt32;
  if (name == "uint" || name == "uint32") return PlyType::kUint32;
  if (name == "float" || name == "float32") return PlyType::kFloat32;
  if (name == "double" || name == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

std::size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 1;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { kAscii, kBinaryLittle, kBinaryBig };

// Reads scalar values from the body of a PLY file; every read is bounds checked.
class PlyBody {
 public:
  PlyBody(const std::string& bytes, std::size_t offset, PlyFormat format)
      : bytes_(bytes), pos_(offset), format_(format) {}

  // False at the end of the data or on a malformed value.
  bool read(PlyType type, double& out) {
    return format_ == PlyFormat::kAscii ? read_ascii(out) : read_binary(type, out);
  }
  std::size_t remaining() const { return bytes_.size() - pos_; }

 private:
  bool read_ascii(double& out) {
    while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_]))) ++pos_;
    if (pos_ >= bytes_.size()) return false;
    const char* begin = bytes_.data() + pos_;
    const char* end = bytes_.data() + bytes_.size();
    const auto r = std::from_chars(begin, end, out);
    if (r.ec != std::errc() ||
        (r.ptr != end && !std::isspace(static_cast<unsigned char>(*r.ptr)))) {
      return false;
    }
    pos_ += static_cast<std::size_t>(r.ptr - begin);
    return true;
  }

  template <typename T>
  T take() {
    unsigned char b[sizeof(T)];
    std::memcpy(b, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    const bool little = format_ == PlyFormat::kBinaryLittle;
    if (little != (std::endian::native == std::endian::little)) std::reverse(b, b + sizeof(T));
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }

  bool read_binary(PlyType type, double& out) {
    if (remaining() < ply_size(type)) return false;
    switch (type) {
      case PlyType::kInt8:
        out = take<std::int8_t>();
        break;
      case PlyType::kUint8:
        out = take<std::uint8_t>();
        break;
      case PlyType::kInt16:
        out = take<std::int16_t>();
        break;
      case PlyType::kUint16:
        out = take<std::uint16_t>();
        break;
      case PlyType::kInt32:
        out = take<std::int32_t>();
        break;
      case PlyType::kUint32:
        out = take<std::uint32_t>();
        break;
      case PlyType::kFloat32:
        out = take<float>();
        break;
      case PlyType::kFloat64:
        out = take<double>();
        break;
    }
    return true;
  }

  const std::string& bytes_;
  std::size_t pos_;
  PlyFormat format_;
};

constexpr std::size_t kMaxPlyHeaderBytes = 1 << 16;
constexpr double kMaxPolygonVertices = 1 << 16;

std::optional<core::Error> read_ply(const std::filesystem::path& path,
                                    const MeshLoadOptions& options, core::TriangleMesh& out) {
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad()) return file_error(ErrorCode::kIo, path, "read failed");
  }
  auto parse_error = [&](const std::string& what) {
    return file_error(ErrorCode::kParse, path, "PLY: " + what);
  };

  // Header: lines up to "end_header".
  const std::size_t header_end = bytes.find("end_header", 0);
  if (bytes.rfind("ply", 0) != 0) return parse_error("no 'ply' magic at the start");
  if (header_end == std::string::npos || header_end > kMaxPlyHeaderBytes) {
    return parse_error("no end_header within the first 64 KiB (truncated header?)");
  }
  std::size_t body = bytes.find('\n', header_end);
  if (body == std::string::npos) return parse_error("truncated after end_header");
  ++body;

  std::optional<PlyFormat> format;
  std::vector<PlyElement> elements;
  std::istringstream header(bytes.substr(0, header_end));
  std::string line;
  std::getline(header, line);  // "ply"
  while (std::getline(header, line)) {
    std::istringstream words(line);
    std::string word;
    if (!(words >> word) || word == "comment" || word == "obj_info") continue;
    if (word == "format") {
      std::string f;
      words >> f;
      if (f == "ascii") {
        format = PlyFormat::kAscii;
      } else if (f == "binary_little_endian") {
        format = PlyFormat::kBinaryLittle;
      } else if (f == "binary_big_endian") {
        format = PlyFormat::kBinaryBig;
      } else {
        return parse_error("unknown format '" + f + "'");
      }
    } else if (word == "element") {
      PlyElement e;
      if (!(words >> e.name >> e.count)) return parse_error("bad element line '" + line + "'");
      elements.push_back(std::move(e));
    } else if (word == "property") {
      if (elements.empty()) return parse_error("property before any element");
      PlyProperty p;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type;
        words >> count_type >> type;
        const auto ct = ply_type(count_type);
        if (!ct) return parse_error("bad list count type in '" + line + "'");
        p.is_list = true;
        p.count_type = *ct;
      }
      const auto t = ply_type(type);
      if (!t || !(words >> p.name)) return parse_error("bad property line '" + line + "'");
      p.type = *t;
      elements.back().properties.push_back(p);
    } else {
      return parse_error("unknown header line '" + line + "'");
    }
  }
  if (!format) return parse_error("no format line");

  PlyBody reader(bytes, body, *format);
  // Polygons as flat vertex indices plus their sizes.
  std::vector<std::int64_t> face_indices;
  std::vector<std::uint32_t> face_sizes;
  std::size_t triangle_total = 0;
  std::uint64_t vertex_count = 0;
  bool have_vertices = false;
  for (const PlyElement& e : elements) {
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    int xyz[3] = {-1, -1, -1};
    int index_list = -1;
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const PlyProperty& p = e.properties[k];
      if (is_vertex && !p.is_list && p.name.size() == 1 && p.name[0] >= 'x' && p.name[0] <= 'z') {
        xyz[p.name[0] - 'x'] = static_cast<int>(k);
      }
      if (is_face && p.is_list &&
          (p.name == "vertex_indices" || p.name == "vertex_index" || index_list < 0)) {
        index_list = static_cast<int>(k);
      }
    }
    if (is_vertex) {
      if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) return parse_error("vertex without x, y, z");
      if (e.count > options.max_vertices) {
        return file_error(
            ErrorCode::kLimitExceeded, path,
            "more than max_vertices = " + std::to_string(options.max_vertices) + " vertices");
      }
      have_vertices = true;
      vertex_count = e.count;
    }
    // Every instance takes at least one byte: a larger count is a truncated
    // or lying file (and must not drive an allocation).
    if (e.properties.empty()) continue;
    if (e.count > reader.remaining()) {
      return parse_error("element '" + e.name + "' claims " + std::to_string(e.count) +
                         " entries, more than the file holds (truncated?)");
    }
    for (std::uint64_t i = 0; i < e.count; ++i) {
      core::Vec3 v = core::Vec3::Zero();
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        double value = 0.0;
        if (!p.is_list) {
          if (!reader.read(p.type, value)) {
            return parse_error("truncated or malformed in element '" + e.name + "' entry " +
                               std::to_string(i));
          }
          for (int c = 0; c < 3; ++c) {
            if (is_vertex && xyz[c] == static_cast<int>(k)) v[c] = value;
          }
          continue;
        }
        double n = 0.0;
        if (!reader.read(p.count_type, n) || n < 0 || n > kMaxPolygonVertices ||
            n != std::floor(n)) {
          return parse_error("bad list length in element '" + e.name + "' entry " +
                             std::to_string(i));
        }
        const bool keep = is_face && index_list == static_cast<int>(k);
        for (int j = 0; j < static_cast<int>(n); ++j) {
          if (!reader.read(p.type, value)) {
            return parse_error("truncated or malformed list in element '" + e.name + "' entry " +
                               std::to_string(i));
          }
          if (keep) {
            if (value != std::floor(value) || std::abs(value) > 9e18) {
              return parse_error("non-integer vertex index in face " + std::to_string(i));
            }
            if (n >= 3) face_indices.push_back(static_cast<std::int64_t>(value));
          }
        }
        if (keep && n >= 3) {  // points and lines are dropped
          triangle_total += static_cast<std::size_t>(n) - 2;
          if (triangle_total > options.max_triangles) {
            return file_error(ErrorCode::kLimitExceeded, path,
                              "more than max_triangles = " + std::to_string(options.max_triangles) +
                                  " triangles");
          }
          face_sizes.push_back(static_cast<std::uint32_t>(n));
        }
      }
      if (is_vertex) out.vertices.push_back(v);
    }
  }
  if (!have_vertices) return parse_error("no vertex element");
  out.triangles.reserve(triangle_total);
  std::size_t first = 0;
  for (std::size_t f = 0; f < face_sizes.size(); ++f) {
    const std::int64_t* poly = face_indices.data() + first;
    const std::size_t n = face_sizes[f];
    first += n;
    for (std::size_t k = 0; k < n; ++k) {
      if (poly[k] < 0 || static_cast<std::uint64_t>(poly[k]) >= vertex_count) {
        return parse_error("face " + std::to_string(f) + " refers to vertex " +
                           std::to_string(poly[k]) + " of " + std::to_string(vertex_count));
      }
    }
    for (std::size_t k = 1; k + 1 < n; ++k) {  // a fan
      out.triangles.push_back({static_cast<std::int32_t>(poly[0]),
                               static_cast<std::int32_t>(poly[k]),
                               static_cast<std::int32_t>(poly[k + 1])});
    }
  }
  return std::nullopt;
}

// Everything but PLY goes through assimp, which must neither throw nor print.
std::optional<core::Error> import_with_assimp(const std::filesystem::path& path,
                                              const MeshLoadOptions& options,
                                              core::TriangleMesh& mesh) {
  install_logger_once();
  thread_log().clear();
  try {
    Assimp::Importer importer;
    // With an explicit up axis, read the file's own coordinates.
    importer.SetPropertyInteger(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION,
                                options.up_axis ? 1 : 0);
    // Only positions matter; without normals and texture coordinates,
    // JoinIdenticalVertices joins every corner shared by several faces.
    importer.SetPropertyInteger(
        AI_CONFIG_PP_RVC_FLAGS,
        aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS | aiComponent_COLORS |
            aiComponent_TEXCOORDS | aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
            aiComponent_TEXTURES | aiComponent_LIGHTS | aiComponent_CAMERAS);
    const aiScene* scene = importer.ReadFile(
        path.string(), aiProcess_RemoveComponent | aiProcess_Triangulate |
                           aiProcess_JoinIdenticalVertices | aiProcess_ValidateDataStructure);
    if (scene == nullptr) {
      const char* why = importer.GetErrorString();
      return file_error(ErrorCode::kParse, path,
                        std::string("cannot parse: ") +
                            (why != nullptr && *why != '\0' ? why : "unknown assimp error") +
                            logged_errors());
    }
    return flatten(*scene, path, options, mesh);
  } catch (const std::bad_alloc&) {
    return file_error(ErrorCode::kLimitExceeded, path, "out of memory while importing");
  } catch (const std::exception& e) {
    return file_error(ErrorCode::kParse, path, std::string("cannot parse: ") + e.what());
  } catch (...) {
    return file_error(ErrorCode::kParse, path, "cannot parse: unknown exception in assimp");
  }
}

std::optional<core::Error> check_coordinates(const core::TriangleMesh& mesh,
                                             const std::filesystem::path& path) {
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const core::Vec3& p = mesh.vertices[i];
    if (!p.allFinite()) {
      return file_error(ErrorCode::kNonFinite, path,
                        "vertex " + std::to_string(i) + " has a NaN or infinite coordinate");
    }
    if (p.cwiseAbs().maxCoeff() > kMaxMeshCoordinateM) {
      return file_error(ErrorCode::kInvalidArgument, path,
                        "vertex " + std::to_string(i) + " lies beyond 1e7 m of the origin");
    }
  }
  return std::nullopt;
}

std::optional<core::Error> check_mesh_to_save(const core::TriangleMesh& mesh,
                                              const std::filesystem::path& path) {
  if (mesh.vertices.empty() || mesh.triangles.empty()) {
    return file_error(ErrorCode::kDegenerateInput, path, "mesh has no vertices or no triangles");
  }
  if (mesh.vertices.size() > kMaxIndexCount) {
    return file_error(ErrorCode::kInvalidArgument, path, "more vertices than int32 indices reach");
  }
  if (auto e = check_coordinates(mesh, path)) return e;
  const auto n = static_cast<std::int64_t>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (const std::int32_t v : mesh.triangles[i]) {
      if (v < 0 || v >= n) {
        return file_error(ErrorCode::kInvalidArgument, path,
                          "triangle " + std::to_string(i) + " refers to vertex " +
                              std::to_string(v) + " of " + std::to_string(n));
      }
    }
  }
  return std::nullopt;
}

void append_double(std::string& out, double value) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), value);
  out.append(buf, r.ptr);
}

void append_int(std::string& out, std::int64_t value) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof(buf), value);
  out.append(buf, r.ptr);
}

std::string encode_obj(const core::TriangleMesh& mesh) {
  std::string out;
  out.reserve(mesh.vertices.size() * 40 + mesh.triangles.size() * 24 + 128);
  out += "# sightline mesh: metres, z up\n# ";
  append_int(out, static_cast<std::int64_t>(mesh.vertices.size()));
  out += " vertices, ";
  append_int(out, static_cast<std::int64_t>(mesh.triangles.size()));
  out += " triangles\n";
  for (const core::Vec3& p : mesh.vertices) {
    out += "v ";
    append_double(out, p.x());
    out += ' ';
    append_double(out, p.y());
    out += ' ';
    append_double(out, p.z());
    out += '\n';
  }
  for (const core::Triangle& t : mesh.triangles) {
    out += 'f';
    for (const std::int32_t v : t) {
      out += ' ';
      append_int(out, std::int64_t{v} + 1);
    }
    out += '\n';
  }
  return out;
}

template <typename T>
void append_le(std::string& out, T value) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(bytes, bytes + sizeof(T));
  out.append(reinterpret_cast<const char*>(bytes), sizeof(T));
}

std::string encode_ply(const core::TriangleMesh& mesh) {
  std::string out =
      "ply\nformat binary_little_endian 1.0\ncomment sightline mesh: metres, z up\nelement vertex ";
  append_int(out, static_cast<std::int64_t>(mesh.vertices.size()));
  out += "\nproperty float x\nproperty float y\nproperty float z\nelement face ";
  append_int(out, static_cast<std::int64_t>(mesh.triangles.size()));
  out += "\nproperty list uchar int vertex_indices\nend_header\n";
  out.reserve(out.size() + mesh.vertices.size() * 12 + mesh.triangles.size() * 13);
  for (const core::Vec3& p : mesh.vertices) {
    append_le(out, static_cast<float>(p.x()));
    append_le(out, static_cast<float>(p.y()));
    append_le(out, static_cast<float>(p.z()));
  }
  for (const core::Triangle& t : mesh.triangles) {
    append_le(out, std::uint8_t{3});
    for (const std::int32_t v : t) append_le(out, v);
  }
  return out;
}

std::string errno_text(int err) { return std::error_code(err, std::generic_category()).message(); }

// Writes `data` to a fresh file beside `path`, syncs it and renames it over
// `path`: readers see the old file or the new one, never a part.
core::Status write_atomically(const std::filesystem::path& path, const std::string& data) {
  static std::atomic<unsigned long> counter{0};
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    return file_error(ErrorCode::kIo, path,
                      "cannot create " + tmp.string() + ": " + errno_text(errno));
  }
  std::size_t done = 0;
  while (done < data.size()) {
    const ::ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      return file_error(ErrorCode::kIo, path, "write failed: " + errno_text(err));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    return file_error(ErrorCode::kIo, path, "cannot flush: " + errno_text(err));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    return file_error(ErrorCode::kIo, path, "cannot rename the temporary file: " + errno_text(err));
  }
  return core::Ok{};
}

}  // namespace

core::Status validate(const MeshLoadOptions& o) {
  if (o.up_axis) {
    const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(*o.up_axis)));
    if (c != 'x' && c != 'y' && c != 'z') return option_error("up_axis", "must be 'x', 'y' or 'z'");
  }
  if (!std::isfinite(o.scale) || !(o.scale > 0.0) || o.scale > 1e6) {
    return option_error("scale", "must be in (0, 1e6]");
  }
  if (!o.transform.matrix().allFinite()) return option_error("transform", "must be finite");
  if (!(std::abs(o.transform.linear().determinant()) > 1e-12)) {
    return option_error("transform", "must have an invertible linear part");
  }
  if (o.bounds) {
    if (!o.bounds->min.allFinite() || !o.bounds->max.allFinite()) {
      return option_error("bounds", "must be finite");
    }
    if (!(o.bounds->max.array() > o.bounds->min.array()).all()) {
      return option_error("bounds", "must have min < max on every axis");
    }
  }
  if (o.max_file_bytes < 1 || o.max_file_bytes > (std::uintmax_t{1} << 40)) {
    return option_error("max_file_bytes", "must be in [1, 2^40]");
  }
  if (o.max_triangles < 1 || o.max_triangles > kMaxIndexCount) {
    return option_error("max_triangles", "must be in [1, 2^31 - 1]");
  }
  if (o.max_vertices < 1 || o.max_vertices > kMaxIndexCount) {
    return option_error("max_vertices", "must be in [1, 2^31 - 1]");
  }
  return core::Ok{};
}

core::Result<World> load_world_mesh(const std::filesystem::path& path,
                                    const MeshLoadOptions& options) {
  if (const core::Status s = validate(options); !s.ok()) return s.error();
  const std::string ext = lower_extension(path);
  const bool collada = ext == ".dae";
  if (!collada && ext != ".obj" && ext != ".ply" && ext != ".stl") {
    return file_error(ErrorCode::kInvalidArgument, path,
                      "unsupported mesh format '" + ext + "' (expected .dae, .obj, .ply or .stl)");
  }

  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) {
    return file_error(ErrorCode::kIo, path, "cannot open: no such file");
  }
  if (!std::filesystem::is_regular_file(st)) {
    return file_error(ErrorCode::kIo, path, "cannot open: not a regular file");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return file_error(ErrorCode::kIo, path, "cannot read its size: " + ec.message());
  if (size == 0) return file_error(ErrorCode::kParse, path, "empty file");
  if (size > options.max_file_bytes) {
    return file_error(ErrorCode::kLimitExceeded, path,
                      std::to_string(size) + " bytes exceed max_file_bytes = " +
                          std::to_string(options.max_file_bytes));
  }
  if (!std::ifstream(path, std::ios::binary).is_open()) {
    return file_error(ErrorCode::kIo, path, "cannot open for reading");
  }

  core::TriangleMesh mesh;
  if (auto e =
          ext == ".ply" ? read_ply(path, options, mesh) : import_with_assimp(path, options, mesh)) {
    return *e;
  }
  if (mesh.triangles.empty()) {
    return file_error(ErrorCode::kDegenerateInput, path, "no triangles in the file");
  }

  // assimp hands COLLADA over y up (it turns a declared Z_UP or X_UP to y);
  // with an override it hands over the file's own axes.
  char up = 'z';
  if (options.up_axis) {
    up = static_cast<char>(std::tolower(static_cast<unsigned char>(*options.up_axis)));
  } else if (collada) {
    up = 'y';
  }
  const Eigen::Affine3d to_world =
      options.transform * Eigen::Affine3d(Eigen::Matrix3d(options.scale * up_to_z(up)));
  // Finite input must stay finite and bounded after the transform, so check
  // both before and after.
  if (auto e = check_coordinates(mesh, path)) {
    if (e->code == ErrorCode::kNonFinite) return *e;
  }
  for (core::Vec3& p : mesh.vertices) p = to_world * p;
  if (auto e = check_coordinates(mesh, path)) return *e;

  World world;
  world.name = path.stem().string();
  if (options.bounds) {
    world.bounds = *options.bounds;
  } else {
    // Over the triangles' corners: vertices of dropped points and lines do not count.
    world.bounds.min = world.bounds.max = mesh.vertices[mesh.triangles.front()[0]];
    for (const core::Triangle& t : mesh.triangles) {
      for (const std::int32_t v : t) {
        world.bounds.min = world.bounds.min.cwiseMin(mesh.vertices[v]);
        world.bounds.max = world.bounds.max.cwiseMax(mesh.vertices[v]);
      }
    }
  }
  world.mesh = std::move(mesh);
  return world;
}

core::Status save_mesh(const core::TriangleMesh& mesh, const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext != ".obj" && ext != ".ply") {
    return file_error(ErrorCode::kInvalidArgument, path,
                      "unsupported export format '" + ext + "' (expected .obj or .ply)");
  }
  if (auto e = check_mesh_to_save(mesh, path)) return *e;
  return write_atomically(path, ext == ".obj" ? encode_obj(mesh) : encode_ply(mesh));
}

}  // namespace sightline::sim
