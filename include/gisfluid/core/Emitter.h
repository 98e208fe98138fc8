#pragma once
/// @file Emitter.h
/// A fluid source: a square nozzle above the ground at a DEM position that releases layers of
/// particles at rest spacing, downwards, so that the emitted volume follows the discharge Q (m^3/s)
/// between its start and end times. The nozzle has n x n particles of volume (2r)^3, with n chosen
/// so the exit speed Q / (n^2 (2r)^2) is close to the requested one; a layer leaves every
/// n^2 (2r)^3 / Q seconds, which is exactly the time the previous layer needs to move one spacing.
#include <cstddef>
#include <cstdint>
#include <limits>

namespace gisfluid {

struct Emitter {
    float x = 0.f, z = 0.f;          ///< nozzle centre, local metres
    double mapX = 0.0, mapY = 0.0;   ///< the same point in the DEM's CRS
    double discharge = 1.0;          ///< Q (m^3/s)
    double start = 0.0;              ///< s
    double end = std::numeric_limits<double>::infinity();
    float elevation = std::numeric_limits<float>::quiet_NaN();  ///< nozzle height (m); NaN = above ground
    int nozzle = 1;                  ///< n: particles per side of the nozzle
    float exitSpeed = 0.f;           ///< Q / (n^2 (2r)^2) (m/s)
    double owedVolume = 0.0;         ///< volume due but not yet released (m^3)
    double emittedVolume = 0.0;      ///< released so far (m^3)
    std::uint64_t emittedParticles = 0;

    /// The volume that should have left between t0 and t1 (s) by the discharge schedule.
    double scheduledVolume(double t0, double t1) const {
        const double a = t0 > start ? t0 : start, b = t1 < end ? t1 : end;
        return b > a ? discharge * (b - a) : 0.0;
    }
};

}  // namespace gisfluid
