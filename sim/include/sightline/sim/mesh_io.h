#pragma once

// Worlds from mesh files made elsewhere (COLLADA, OBJ and STL read with
// assimp; PLY read here, because assimp 5.2's PLY importer hangs or reads out
// of bounds on truncated files) and export of any mesh to OBJ or PLY for
// inspection (issue 3, "Worlds"). No assimp type crosses this header.
//
// Frames. The simulator's world frame is metres with z up. A file is read in
// its own unit and up axis and brought into that frame in this order:
//   1. the file's unit (COLLADA <unit meter=...>; other formats carry none and
//      are taken as metres),
//   2. the up axis: the file axis named by MeshLoadOptions::up_axis, or the
//      file's declaration when unset, is turned onto +z by a proper rotation
//      (x up: (x, y, z) -> (-y, -z, x); y up: (x, y, z) -> (x, -z, y)),
//   3. MeshLoadOptions::scale,
//   4. MeshLoadOptions::transform.
// Only COLLADA declares an up axis (<up_axis>, default Y_UP). OBJ, PLY and STL
// declare none and are taken as z up, the frame save_mesh() writes, so that a
// saved world loads back unchanged; pass up_axis = 'y' for a y-up OBJ (the
// usual export of Blender and most game tools). Some files lie about their up
// axis (pittsburgh_mine.dae says Y_UP and is z up): up_axis overrides them.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>

#include <Eigen/Geometry>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/sim/world.h"

namespace sightline::sim {

/// How load_world_mesh() brings a mesh file into the world frame.
struct MeshLoadOptions {
  /// Which axis of the file points up: 'x', 'y' or 'z' (lower or upper case).
  /// Unset: trust the file (COLLADA's <up_axis>; z for formats without one).
  std::optional<char> up_axis;
  /// Uniform factor applied after the file's unit, dimensionless.
  /// Range (0, 1e6], finite.
  double scale = 1.0;
  /// Applied last, in metres (world frame). Must be finite with an invertible
  /// linear part.
  Eigen::Affine3d transform = Eigen::Affine3d::Identity();
  /// The explorable region (World::bounds), metres, world frame. Unset: the
  /// axis-aligned bounds of the loaded mesh. Must be finite with min < max on
  /// every axis.
  std::optional<Bounds> bounds;
  /// Refuse files larger than this, bytes. Range [1, 2^40].
  std::uintmax_t max_file_bytes = std::uintmax_t{1} << 30;
  /// Refuse meshes with more triangles or more vertices than these (after
  /// triangulation). Range [1, 2^31 - 1].
  std::size_t max_triangles = 50'000'000;
  std::size_t max_vertices = 50'000'000;
};

/// Checks every field against its documented range; the message names the field.
core::Status validate(const MeshLoadOptions& options);

/// Largest coordinate magnitude a loaded or saved mesh may have, metres.
inline constexpr double kMaxMeshCoordinateM = 1e7;

/// Loads a mesh file (.dae, .obj, .ply, .stl; the extension is matched without
/// regard to case) as a World: name = the file's stem, mesh in metres with z up
/// (every node of the file's scene graph flattened into one indexed mesh under
/// its node transform, polygons triangulated, points and lines dropped; for
/// assimp's formats vertices at the same position are joined, a PLY keeps its
/// own vertex list), bounds as MeshLoadOptions::bounds says (a flat mesh gives
/// flat bounds), no start poses and no landmarks. PLY: ascii and binary of
/// either byte order, any scalar types, extra properties and elements skipped,
/// faces from the list property vertex_indices (or vertex_index).
///
/// Errors (each message names the file): kIo when it cannot be opened or is
/// not a regular file; kInvalidArgument for invalid options or an unsupported
/// extension; kLimitExceeded beyond max_file_bytes, max_triangles or
/// max_vertices; kParse for an empty, truncated or malformed file (assimp's own
/// message is kept); kDegenerateInput for a file without triangles;
/// kNonFinite for a NaN or infinite coordinate; kInvalidArgument for a
/// coordinate beyond kMaxMeshCoordinateM after the transform. Never throws for
/// bad files. assimp's log goes nowhere near stdout: its errors end up in the
/// returned message. Safe to call from several threads at once.
core::Result<World> load_world_mesh(const std::filesystem::path& path,
                                    const MeshLoadOptions& options = {});

/// Writes `mesh` to `path` in the format its extension names: ".obj" (text:
/// `v x y z` lines with the shortest decimal that reads back to the same
/// double, then 1-based `f a b c` lines) or ".ply" (binary little endian,
/// vertices as float32 x y z, faces as uchar count + int32 indices: single
/// precision, like the ray caster). The file is written beside `path` under a
/// temporary name, flushed to disk and renamed over `path`, so a reader never
/// sees half a file and a failed save leaves any old file in place.
///
/// Errors (each message names the file): kInvalidArgument for another
/// extension, a triangle index outside [0, vertices.size()) or a coordinate
/// beyond kMaxMeshCoordinateM; kNonFinite for a NaN or infinite coordinate;
/// kDegenerateInput for a mesh without vertices or triangles; kIo when the
/// file cannot be written.
core::Status save_mesh(const core::TriangleMesh& mesh, const std::filesystem::path& path);

}  // namespace sightline::sim
