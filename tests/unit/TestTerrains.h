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

}  // namespace gisfluid::test_terrains
