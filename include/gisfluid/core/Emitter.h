#pragma once
/// @file Emitter.h
/// A fluid source: a square nozzle above the ground at a DEM position (or a disc of columns on
/// the ground) that releases layers of particles at rest spacing, downwards, so that the emitted
/// volume follows the discharge Q (m^3/s) between its start and end times. The nozzle has n x n
/// particles of volume (2r)^3, with n chosen so the exit speed Q / (n^2 (2r)^2) is close to the
/// requested one; a layer takes n^2 (2r)^3 / Q seconds, the time the previous one needs to move
/// one spacing, and leaves particle by particle, centre-most columns first, as their volume
/// comes due. When the schedule ends, what is still owed leaves as the nearest whole number of
/// particles, so a finished release has emitted ∫Q dt to within half a particle.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace gisfluid {

struct Emitter {
    float x = 0.f, z = 0.f;          ///< nozzle centre, local metres
    double mapX = 0.0, mapY = 0.0;   ///< the same point in the DEM's CRS
    double discharge = 1.0;          ///< Q (m^3/s)
    double start = 0.0;              ///< s
    double end = std::numeric_limits<double>::infinity();
    float elevation = std::numeric_limits<float>::quiet_NaN();  ///< nozzle height (m); NaN = above ground
    int nozzle = 1;                  ///< n: particles per side of the nozzle (of its bounding square)
    float radius = 0.f;              ///< the disc's radius (m); 0: the whole n x n square
    std::vector<std::uint8_t> mask;  ///< n x n (a * n + b): 1 where a disc has a column; empty: all
    std::size_t columns() const {    ///< particles a layer
        std::size_t k = 0;
        for (std::uint8_t m : mask) k += m;
        return mask.empty() ? std::size_t(nozzle) * std::size_t(nozzle) : k;
    }
    bool hasColumn(int a, int b) const { return mask.empty() || mask[std::size_t(a) * std::size_t(nozzle) + std::size_t(b)]; }
    /// The columns (k = a n + b), centre-most first: the order a layer fills in. Set with the
    /// nozzle (Simulation::addSourceLocal), so a step's emission does not sort them again.
    std::vector<int> columnOrder;
    /// Each column's start height on the bare ground (or at `elevation`), n x n: worked out at
    /// the first emission and kept (the ground under a nozzle never changes), so that a step's
    /// emission does not sample the terrain again (Simulation::columnStarts).
    mutable std::vector<float> columnGround;
    float exitSpeed = 0.f;           ///< Q / (n^2 (2r)^2) (m/s)
    double owedVolume = 0.0;         ///< volume due but not yet released (m^3)
    double emittedVolume = 0.0;      ///< released so far (m^3)
    std::uint64_t emittedParticles = 0;

    /// A hydrograph: Q(t) linear between rows (time_s ascending), 0 before the first and after
    /// the last row. Empty: the constant `discharge` between start and end.
    std::vector<double> hydroTime, hydroDischarge;

    /// When the schedule ends (s): `end`, or the hydrograph's last row; infinity for a source
    /// that never stops.
    double scheduleEnd() const { return hydroTime.empty() ? end : hydroTime.back(); }

    /// The volume that should have left between t0 and t1 (s) by the discharge schedule: the
    /// integral of Q dt, exact for the piecewise-linear hydrograph (trapezoids).
    double scheduledVolume(double t0, double t1) const {
        if (hydroTime.empty()) {
            const double a = t0 > start ? t0 : start, b = t1 < end ? t1 : end;
            return b > a ? discharge * (b - a) : 0.0;
        }
        double v = 0.0;
        for (std::size_t k = 0; k + 1 < hydroTime.size(); ++k) {
            const double ta = hydroTime[k], tb = hydroTime[k + 1];
            const double a = t0 > ta ? t0 : ta, b = t1 < tb ? t1 : tb;
            if (!(b > a) || !(tb > ta)) continue;
            auto q = [&](double t) { return hydroDischarge[k] + (hydroDischarge[k + 1] - hydroDischarge[k]) * (t - ta) / (tb - ta); };
            v += 0.5 * (q(a) + q(b)) * (b - a);
        }
        return v;
    }
};

}  // namespace gisfluid
