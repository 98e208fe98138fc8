#pragma once
/// @file BowlWithBlock.h
/// The render tests' water (test_viewer_nodes, test_offscreen_context).
#include <memory>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Scene.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SyntheticTerrain.h"

namespace gisfluid::test {

/// The fluid node's test water: a 4 x 2 x 4 m block at r = 0.25 m in a bowl 20 m wide, 4 m deep.
struct BowlWithBlock {
    /// A synthetic bowl `size` m wide and `depth` m deep, water of radius r.
    static Scene bowlScene(double size = 20, double depth = 4, double r = 0.25) {
        Scene scene;
        scene.terrain.synthetic = true;
        scene.terrain.syntheticSpec.type = "bowl";
        scene.terrain.syntheticSpec.sizeX = size;
        scene.terrain.syntheticSpec.sizeZ = size;
        scene.terrain.syntheticSpec.depth = depth;
        scene.fluid.particleRadius = r;
        return scene;
    }
    Scene scene = bowlScene();
    std::shared_ptr<const Heightfield> terrain =
        std::make_shared<const Heightfield>(makeSyntheticTerrain(scene.terrain.syntheticSpec));
    Simulation sim{resolveConfig(scene, terrain.get()), terrain};
    BowlWithBlock() {
        BlockSpec b;
        b.min[0] = 8; b.min[1] = 1; b.min[2] = 8;
        b.max[0] = 12; b.max[1] = 3; b.max[2] = 12;
        sim.addBlock(b);
    }
};

}  // namespace gisfluid::test
