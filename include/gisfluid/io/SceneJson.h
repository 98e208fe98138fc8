#pragma once
/// @file SceneJson.h
/// Scene files: JSON -> gisfluid::Scene, with strict validation. Every key, type, default and
/// range is documented in docs/scene-format.md.
///
/// Every error throws gisfluid::InputError with one line that names the file, the full key path
/// (e.g. `sources[1].x`) and the bad value, e.g.
///   data/scenes/x.json: fluid.particle_radius: must be > 0 (got -1)
///   data/scenes/x.json: unknown key 'fluid.stifness' (did you mean 'fluid.stiffness'?)
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gisfluid/core/Scene.h"

namespace gisfluid::io {

/// A scene file is at most this large (a scene is a few KB; the limit refuses a wrong file fast).
constexpr std::size_t kMaxSceneBytes = std::size_t(4) << 20;
/// ... and nested at most this deep (a scene needs 4 levels).
constexpr int kMaxSceneNesting = 32;

/// A source from outside the scene file (--source X,Y[,Q]): it becomes an element of `sources`,
/// after the file's own and before the overrides, so that --set sources.N.start / end /
/// hydrograph reach it. discharge <= 0: none given (emission.default_discharge). `label` is how
/// messages name it (SourceSpec::label), e.g. "--source 745834,4051181,5".
struct ExtraSource {
    double x = 0.0, y = 0.0, discharge = -1.0;
    std::string label;
};

/// Reads a scene file; overrides are "dotted.key=value" strings applied to the JSON before
/// validation (--set), after extraSources are appended to its sources. The file may hold // and
/// /* */ comments.
Scene loadScene(const std::string& path, const std::vector<std::string>& overrides = {},
                const std::vector<ExtraSource>& extraSources = {});

/// loadScene on a scene's text (what the file holds): the same checks, messages and result.
Scene sceneFromText(const std::string& text, const std::string& path, const std::vector<std::string>& overrides = {},
                    const std::vector<ExtraSource>& extraSources = {});

/// A scene for a bare DEM file (gisfluid DEM-file): {"terrain":{"dem":path}} plus extraSources
/// and the overrides. The DEM path is kept as given; Scene::path is "".
Scene sceneForDem(const std::string& demPath, const std::vector<std::string>& overrides = {},
                  const std::vector<ExtraSource>& extraSources = {});

/// Validates a JSON document into a Scene; `path` is used in messages and to resolve a relative
/// terrain.dem against the scene file's directory. Scene::path = path.
Scene sceneFromJson(const nlohmann::json& doc, const std::string& path);

/// Applies one "a.b.c=value" to doc. The value is parsed as JSON when it parses (1e6, true,
/// [1,2,3], "text"), `nan`/`inf`/`-inf` become those numbers (so that validation rejects them by
/// name), anything else is taken as a string. Array elements by index: sources.0.discharge=5;
/// an index equal to the array's size appends. Missing objects on the way are created (a missing
/// node followed by an index becomes an array). Throws InputError naming the assignment when it
/// is malformed (no '=', an empty key or key segment, an index out of range, a path through a
/// value that is not an object or array).
void applyOverride(nlohmann::json& doc, const std::string& assignment);

}  // namespace gisfluid::io
