#pragma once
/// @file SyntheticTerrain.h
/// Analytic terrains for validation and tests (no DEM file, no GDAL): a flat plane, a tilted
/// plane and a paraboloid bowl, as regular Heightfields in local metres.
#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Scene.h"

namespace gisfluid {

/// Builds the grid a `terrain.synthetic` scene asks for.
///
/// Nodes per axis: n = round(size / spacing) + 1 (at least 2); the spacing is then adjusted to
/// size / (n - 1) so that the grid spans exactly the requested extent. Node (col, row) lies at
/// x = col * dx, z = row * dz.
///  - "flat":  h = elevation everywhere.
///  - "slope": h = elevation - x * tan(slope_deg): the plane falls along +x.
///  - "bowl":  h = elevation - depth * (1 - r^2 / R^2) for r < R, else elevation, where r is the
///             distance from the grid's centre and R half the smaller extent (lowest at the centre).
/// The frame is the identity (origin 0, 1 map unit per metre on both axes, not geographic), so
/// source positions of a synthetic scene are local metres.
///
/// Throws InputError (naming `terrain.synthetic...`) for an unknown type, a non-positive or
/// non-finite size or spacing, more than 8193 nodes per axis, slope_deg outside [0, 89] or a
/// negative depth.
Heightfield makeSyntheticTerrain(const SyntheticTerrain& spec);

/// Most nodes per axis a synthetic terrain may have.
constexpr int kMaxSyntheticNodesPerAxis = 8193;

}  // namespace gisfluid
