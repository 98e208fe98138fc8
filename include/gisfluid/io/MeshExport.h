#pragma once
/// @file MeshExport.h
/// Particles and surface meshes for ParaView, MeshLab and CloudCompare:
///  - particles: VTK legacy POLYDATA (binary, big-endian as the format requires; points,
///    one vertex cell per point, point data velocity, density, pressure, id) or PLY
///    (binary_little_endian; x y z vx vy vz density pressure id);
///  - surface mesh: Wavefront OBJ (v, vn, f a//a b//b c//c) or PLY (binary_little_endian;
///    x y z nx ny nz, faces as uchar-counted int lists).
/// Coordinates are the simulation's local metres (x east, y up, z along DEM rows from node
/// (0, 0)); the map position of the origin is written into the file's comment.
/// Every file is written atomically (writeFileAtomically): a failed write leaves no file.
#include <string>

#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/Particles.h"

namespace gisfluid::io {

/// Lower-case extension of @p path including the dot (".vtk"), or "".
std::string extensionOf(const std::string& path);

/// "dir/flow.vtk", 12 -> "dir/flow_000012.vtk" (numbered files of --every N).
std::string numberedPath(const std::string& path, long frame);

/// Writes the particles to a .vtk or .ply file (by extension; InputError for another one).
/// @param comment one line (no newline) for the file's header, e.g. time and map origin
void writeParticles(const std::string& path, const Particles& particles,
                    const std::string& comment = "");

/// Writes the mesh to a .obj or .ply file (by extension; InputError for another one).
void writeMesh(const std::string& path, const SurfaceMesh& mesh, const std::string& comment = "");

}  // namespace gisfluid::io
