#pragma once
/// @file TestTerrains.h
/// Synthetic terrains the unit tests share.
#include <memory>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/SyntheticTerrain.h"

namespace gisfluid::test_terrains {

/// A flat DEM at 5 m of `size` x `size` m with `spacing` m cells.
inline std::shared_ptr<const Heightfield> flatTerrain(double size, double spacing) {
    SyntheticTerrain s;
    s.type = "flat";
    s.sizeX = size;
    s.sizeZ = size;
    s.spacing = spacing;
    s.elevation = 5.0;
    return std::make_shared<const Heightfield>(makeSyntheticTerrain(s));
}

/// A plane of `sizeX` x `sizeZ` m in `spacing` m cells, at `elevation` m at x = 0, falling along
/// +x at `slopeDeg` degrees.
inline std::shared_ptr<const Heightfield> slopeTerrain(double sizeX, double sizeZ, double spacing, double elevation,
                                                       double slopeDeg) {
    SyntheticTerrain s;
    s.type = "slope";
    s.sizeX = sizeX;
    s.sizeZ = sizeZ;
    s.spacing = spacing;
    s.elevation = elevation;
    s.slopeDeg = slopeDeg;
    return std::make_shared<const Heightfield>(makeSyntheticTerrain(s));
}

}  // namespace gisfluid::test_terrains
