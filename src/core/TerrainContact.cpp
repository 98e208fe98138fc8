#include "gisfluid/core/TerrainContact.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gisfluid {
namespace {

using Index = std::ptrdiff_t;

/// A small lift above the surface that survives float rounding at the terrain's elevation.
float liftAbove(float ground, float radius) {
    const float ulp = std::abs(ground) * std::numeric_limits<float>::epsilon();
    return std::max(1e-3f * radius, 8.f * ulp);
}

}  // namespace

float frictionVelocity(float ut, float y, const BedFriction& bed) {
    constexpr float kKarman = 0.41f, kSublayer = 11.f;
    if (!(ut > 0.f) || !(y > 0.f)) return 0.f;
    const float nu = bed.viscosity, ks = bed.roughness;
    const float laminar = std::sqrt(nu * ut / y);  // u+ = y+
    if (ks <= 0.f && y * laminar / nu < kSublayer) return laminar;
    // fixed point of u* = κ u_t / ln(y / y0(u*)), from the fully rough or the laminar estimate;
    // ln(y / y0) >= 1 keeps a particle within the roughness height finite (u* <= κ u_t)
    float us = ks > 0.f ? kKarman * ut / std::max(1.f, std::log(30.f * y / ks)) : laminar;
    for (int k = 0; k < 12; ++k) {
        const float previous = us, y0 = nu / (9.f * us) + ks / 30.f;
        us = kKarman * ut / std::max(1.f, std::log(y / y0));
        if (std::abs(us - previous) <= 1e-4f * us) break;
    }
    // slow water over a rough bed can still sit in the viscous sublayer
    return y * us / nu < kSublayer ? laminar : us;
}

double stricklerRoughness(double manningN) { return std::pow(21.1 * manningN, 6.0); }
double stricklerManningN(double roughness) { return std::pow(roughness, 1.0 / 6.0) / 21.1; }

namespace {

constexpr std::int64_t kEmptyKey = std::numeric_limits<std::int64_t>::min();
constexpr std::int64_t kKeyStride = std::int64_t(1) << 32;  ///< key = z << 32 | x (columns or tiles)

/// Open addressing over (x, z) keys in `keys`, emptied to a power of two >= 2n slots (assign
/// keeps the capacity: no allocation once it has grown), linear probing.
struct KeySlots {
    std::vector<std::int64_t>& keys;
    std::size_t cap = 16;
    int bits = 0;
    KeySlots(std::vector<std::int64_t>& k, std::size_t n) : keys(k) {
        while (cap < 2 * n) cap <<= 1;
        while ((std::size_t(1) << bits) < cap) ++bits;
        keys.assign(cap, kEmptyKey);
    }
    /// The key's slot, or the empty one where it would go. Fibonacci hashing: the product's top
    /// bits, which both halves of the key reach (its middle bits see only x: every column of
    /// one x shared a slot's probe chain).
    std::size_t slot(std::int64_t key) const {
        std::size_t h = std::size_t((std::uint64_t(key) * 0x9E3779B97F4A7C15ull) >> (64 - bits));
        while (keys[h] != kEmptyKey && keys[h] != key) h = (h + 1) & (cap - 1);
        return h;
    }
};

/// The binomial weights (1 4 6 4 1) / 16 at offsets -2..2, zero beyond.
float binomial(int k) {
    constexpr float kW[5] = {1.f, 4.f, 6.f, 4.f, 1.f};
    return k >= -2 && k <= 2 ? kW[k + 2] / 16.f : 0.f;
}

/// columnDepths over the tiles of kColumnTile x kColumnTile columns that hold water, each a
/// dense grid with a margin of `reach` columns copied from its neighbours: the raw volumes, then
/// the separable smoothing, x then z, as over one grid. @return false (nothing done) where the
/// tiles would hold more than kTiledCellsPerParticle cells a particle (water scattered as spray).
bool tiledColumnDepths(const Particles& p, float spacing, double particleVolume, std::vector<float>& depth,
                       ColumnDepthTable& table, std::vector<float>* gradX, std::vector<float>* gradZ) {
    constexpr std::int64_t T = kColumnTile;
    const std::size_t n = p.size();
    const bool grad = gradX && gradZ;
    const std::int64_t R = grad ? 3 : 2;  // the stencil's half width: 2, 3 with the gradient's difference
    const std::int64_t P = T + 2 * R;     // a tile's side with its margins
    const std::size_t P2 = std::size_t(P * P);
    const float inv = 1.f / spacing;
    // each particle's tile (its key tz << 32 | tx in the table) and cell in it
    const KeySlots slots(table.keys, n);
    std::vector<std::int64_t>& keys = table.keys;
    table.tileOfSlot.resize(slots.cap);
    table.tiles.clear();
    auto floorDiv = [](std::int64_t a) { return a >= 0 ? a / T : -((-a + T - 1) / T); };
    table.own.assign(n, -1);
    std::int64_t lastKey = kEmptyKey, lastTile = 0;  // the particles come in the grid's order: runs share a tile
    for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(p.x[i]) || !std::isfinite(p.z[i])) continue;
        const float fx = std::floor(p.x[i] * inv), fz = std::floor(p.z[i] * inv);
        if (!(std::abs(fx) < 1e15f) || !(std::abs(fz) < 1e15f)) continue;  // past any DEM: no column
        const std::int64_t cx = std::int64_t(fx), cz = std::int64_t(fz), tx = floorDiv(cx), tz = floorDiv(cz);
        const std::int64_t key = tz * kKeyStride + tx;
        if (key != lastKey) {
            const std::size_t h = slots.slot(key);
            if (keys[h] == kEmptyKey) {
                keys[h] = key;
                table.tileOfSlot[h] = std::int64_t(table.tiles.size());
                table.tiles.push_back({tx, tz});
            }
            lastKey = key;
            lastTile = table.tileOfSlot[h];
        }
        table.own[i] = lastTile * std::int64_t(P2) + (cz - tz * T + R) * P + (cx - tx * T + R);
    }
    const std::size_t tiles = table.tiles.size(), cells = tiles * P2;
    if (cells > std::max<std::size_t>(4096, kTiledCellsPerParticle * n)) return false;
    const float share = float(particleVolume) / (spacing * spacing);
    table.raw.assign(cells, 0.f);
    for (std::size_t i = 0; i < n; ++i)
        if (table.own[i] >= 0) table.raw[std::size_t(table.own[i])] += share;
    // the margins: each of the 8 neighbouring tiles' columns within `reach` of the tile
    for (std::size_t t = 0; t < tiles; ++t)
        for (std::int64_t dtz = -1; dtz <= 1; ++dtz)
            for (std::int64_t dtx = -1; dtx <= 1; ++dtx) {
                if (dtx == 0 && dtz == 0) continue;
                const std::size_t h = slots.slot((table.tiles[t][1] + dtz) * kKeyStride + table.tiles[t][0] + dtx);
                if (keys[h] == kEmptyKey) continue;
                const float* from = &table.raw[std::size_t(table.tileOfSlot[h]) * P2];
                float* to = &table.raw[t * P2];
                // this tile's cells (x, z) over the neighbour's interior: x - dtx T in [R, R + T)
                const std::int64_t x0 = std::max<std::int64_t>(0, R + dtx * T), x1 = std::min(P, R + dtx * T + T);
                const std::int64_t z0 = std::max<std::int64_t>(0, R + dtz * T), z1 = std::min(P, R + dtz * T + T);
                for (std::int64_t z = z0; z < z1; ++z)
                    for (std::int64_t x = x0; x < x1; ++x) to[z * P + x] = from[(z - dtz * T) * P + (x - dtx * T)];
            }
    // along x at the interior's columns, every row (the margins' too): the weights w, and (the
    // gradient) w(k-1) - w(k+1)
    table.alongX.assign(cells, 0.f);
    if (grad) table.alongXGrad.assign(cells, 0.f);
    for (std::size_t t = 0; t < tiles; ++t)
        for (std::int64_t z = 0; z < P; ++z)
            for (std::int64_t x = R; x < R + T; ++x) {
                const std::size_t c = t * P2 + std::size_t(z * P + x);
                const float* row = &table.raw[c];
                float sm = 0.f;
                for (int k = -2; k <= 2; ++k) sm += binomial(k) * row[k];
                table.alongX[c] = sm;
                if (!grad) continue;
                float d = 0.f;
                for (int k = -3; k <= 3; ++k) d += (binomial(k - 1) - binomial(k + 1)) * row[k];
                table.alongXGrad[c] = d;
            }
    // along z at each particle's column
    const std::ptrdiff_t stride = std::ptrdiff_t(P);
    for (std::size_t i = 0; i < n; ++i) {
        if (table.own[i] < 0) continue;
        const float* a = &table.alongX[std::size_t(table.own[i])];
        float sum = 0.f;
        for (int k = -2; k <= 2; ++k) sum += binomial(k) * a[k * stride];
        depth[i] = sum;
        if (!grad) continue;
        const float* d = &table.alongXGrad[std::size_t(table.own[i])];
        float gx = 0.f, gz = 0.f;
        for (int k = -2; k <= 2; ++k) gx += binomial(k) * d[k * stride];
        for (int k = -3; k <= 3; ++k) gz += (binomial(k - 1) - binomial(k + 1)) * a[k * stride];
        (*gradX)[i] = gx * 0.5f * inv;
        (*gradZ)[i] = gz * 0.5f * inv;
    }
    table.tiled = true;
    return true;
}

}  // namespace

void columnDepths(const Particles& p, float spacing, double particleVolume, std::vector<float>& depth) {
    ColumnDepthTable table;
    columnDepths(p, spacing, particleVolume, depth, table);
}

void columnDepths(const Particles& p, float spacing, double particleVolume, std::vector<float>& depth,
                  ColumnDepthTable& table, std::vector<float>* gradX, std::vector<float>* gradZ) {
    const std::size_t n = p.size();
    depth.assign(n, 0.f);
    const bool grad = gradX && gradZ;
    if (grad) {
        gradX->assign(n, 0.f);
        gradZ->assign(n, 0.f);
    }
    table.tiled = false;
    if (n == 0 || !(spacing > 0.f)) return;
    if (table.useTiles && tiledColumnDepths(p, spacing, particleVolume, depth, table, gradX, gradZ)) return;
    // open addressing over the occupied columns: key (column x, column z), the volume per area
    const KeySlots slots(table.keys, n);
    std::vector<std::int64_t>& keys = table.keys;
    std::vector<float>& vals = table.vals;
    std::vector<std::int64_t>& own = table.own;
    vals.assign(slots.cap, 0.f);
    own.assign(n, kEmptyKey);
    // each occupied column's smoothed depth and gradient, computed once for all its particles
    table.smoothed.assign(3 * slots.cap, std::numeric_limits<float>::quiet_NaN());
    const float inv = 1.f / spacing, share = float(particleVolume) / (spacing * spacing);
    for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(p.x[i]) || !std::isfinite(p.z[i])) continue;
        const std::int64_t cx = std::int64_t(std::floor(p.x[i] * inv)), cz = std::int64_t(std::floor(p.z[i] * inv));
        const std::int64_t key = cz * kKeyStride + cx;
        own[i] = key;
        const std::size_t h = slots.slot(key);
        keys[h] = key;
        vals[h] += share;
    }
    for (std::size_t i = 0; i < n; ++i) {
        if (own[i] == kEmptyKey) continue;
        const std::size_t self = slots.slot(own[i]);
        float* out = &table.smoothed[3 * self];
        if (std::isnan(out[0])) {
            // H = the smoothed depth at the column; its gradient the central difference of H over
            // the two neighbouring columns, (H(c+1) - H(c-1)) / 2s, i.e. the raw volumes weighed by
            // w(k-1) - w(k+1) over offsets -3..3 along the axis and w across it
            float sum = 0.f, gx = 0.f, gz = 0.f;
            const int reach = grad ? 3 : 2;
            for (int dz = -reach; dz <= reach; ++dz)
                for (int dx = -reach; dx <= reach; ++dx) {
                    const float wx = binomial(dx), wz = binomial(dz), dwx = binomial(dx - 1) - binomial(dx + 1),
                                dwz = binomial(dz - 1) - binomial(dz + 1);
                    if (wx * wz == 0.f && dwx * wz == 0.f && wx * dwz == 0.f) continue;
                    const std::size_t h = slots.slot(own[i] + dz * kKeyStride + dx);
                    if (keys[h] == kEmptyKey) continue;
                    sum += wx * wz * vals[h];
                    gx += dwx * wz * vals[h];
                    gz += wx * dwz * vals[h];
                }
            out[0] = sum;
            out[1] = gx * 0.5f * inv;
            out[2] = gz * 0.5f * inv;
        }
        depth[i] = out[0];
        if (grad) {
            (*gradX)[i] = out[1];
            (*gradZ)[i] = out[2];
        }
    }
}

float TerrainContact::stableDt() const {
    float dt = std::numeric_limits<float>::infinity();
    if (m_params.kStiff > 0.f) dt = std::min(dt, 1.f / std::sqrt(m_params.kStiff));
    if (m_params.kDamp > 0.f) dt = std::min(dt, 1.f / m_params.kDamp);
    return dt;
}

void TerrainContact::applyRebound(const Heightfield* terrain, const WallBox& box, Particles& p,
                                  const ContactParams& params) const {
    const Index n = Index(p.size());
    const float R = params.radius, ks = params.kStiff, kd = params.kDamp;
    const bool paper = params.model == ContactParams::Model::Paper;
    // eq. (4.2) for one contact with distance d along unit normal (nx, ny, nz)
    auto rebound = [&](Index i, float d, float nx, float ny, float nz) {
        if (!(d < R)) return;
        const float spring = paper ? ks * (2.f * R - d) : ks * (R - d);
        const float un = p.vx[i] * nx + p.vy[i] * ny + p.vz[i] * nz;
        const float f = std::max(0.f, spring - kd * un);
        p.ax[i] += f * nx;
        p.ay[i] += f * ny;
        p.az[i] += f * nz;
    };
    // the bed's shear stress on its first layer (the law of the wall, TerrainContact.h)
    const BedFriction& bed = params.bed;
    const float layer = bed.layer, step = params.step;
    const bool manning = bed.manning && params.columnDepth;
    const bool columnPressure = manning && bed.columnPressure && params.columnGradX && params.columnGradZ;
    auto friction = [&](Index i, float d, float nx, float ny, float nz, float ks, bool overTerrain) {
        if (!bed.enabled) return;
        if (columnPressure && overTerrain && d < layer) {
            // the sheet's hydrostatic push, -g ∇h, on its bed particles (BedFriction::columnPressure)
            const float wgt = std::clamp(2.f - params.columnDepth[i] / layer, 0.f, 1.f);
            p.ax[i] -= wgt * bed.gravity * params.columnGradX[i];
            p.az[i] -= wgt * bed.gravity * params.columnGradZ[i];
        }
        const bool column = manning && overTerrain && ks > 0.f;
        const float hc = column ? std::max(params.columnDepth[i], 1e-3f * layer) : 0.f;
        // Manning acts on the column's water, not on spray above it (a jet falling from a nozzle)
        if (column ? !(d < hc + layer) : !(d < layer)) return;
        const float un = p.vx[i] * nx + p.vy[i] * ny + p.vz[i] * nz;
        const float tx = p.vx[i] - un * nx, ty = p.vy[i] - un * ny, tz = p.vz[i] - un * nz;
        const float ut = std::sqrt(tx * tx + ty * ty + tz * tz);
        if (!(ut > 0.f)) return;
        if (column) {
            // a = g n² u_t² / h^(4/3), n² = k_s^(1/3) / 21.1² (TerrainContact.h)
            float a = bed.gravity * std::cbrt(ks) / (21.1f * 21.1f) * ut * ut / (hc * std::cbrt(hc));
            if (step > 0.f) a = std::min(a, ut / step);
            p.ax[i] -= a * tx / ut;
            p.ay[i] -= a * ty / ut;
            p.az[i] -= a * tz / ut;
            return;
        }
        // a particle pushed into the bed reads the law a tenth of a layer above it
        BedFriction here = bed;
        here.roughness = ks;
        const float us = frictionVelocity(ut, std::max(d, 0.1f * layer), here);
        float a = us * us / layer;
        if (step > 0.f) a = std::min(a, ut / step);  // it stops a particle, never reverses it
        p.ax[i] -= a * tx / ut;
        p.ay[i] -= a * ty / ut;
        p.az[i] -= a * tz / ut;
    };
#pragma omp parallel for schedule(static) if (n >= 4096)
    for (Index i = 0; i < n; ++i) {
        // the bed under the particle: the terrain, or a box's floor where that is nearer (a
        // pool laid on the terrain has both; its water feels one bed)
        float bedD = std::numeric_limits<float>::infinity(), bedKs = bed.roughness;
        bool overTerrain = false;
        Eigen::Vector3f bedN(0.f, 1.f, 0.f);
        if (terrain) {
            float ground;
            Eigen::Vector3f nrm;
            // Step 1: T_i straight below X_i, on the triangle of eq. (4.1); Step 2: d = |X_i - T_i|
            // (signed: below the surface d < 0 and the spring pushes harder).
            if (terrain->sample(p.x[i], p.z[i], ground, &nrm)) {
                rebound(i, p.y[i] - ground, nrm.x(), nrm.y(), nrm.z());
                bedD = p.y[i] - ground;
                bedN = nrm;
                overTerrain = true;
                // a roughness raster's k_s at the nearest node, the scene's one where it has none
                if (bed.enabled) bedKs = terrain->bedRoughnessAt(p.x[i], p.z[i], bed.roughness);
            }
        }
        if (box.enabled) {
            rebound(i, p.x[i] - box.min[0], 1.f, 0.f, 0.f);
            rebound(i, box.max[0] - p.x[i], -1.f, 0.f, 0.f);
            rebound(i, p.y[i] - box.min[1], 0.f, 1.f, 0.f);
            rebound(i, box.max[1] - p.y[i], 0.f, -1.f, 0.f);
            rebound(i, p.z[i] - box.min[2], 0.f, 0.f, 1.f);
            rebound(i, box.max[2] - p.z[i], 0.f, 0.f, -1.f);
            if (p.y[i] - box.min[1] < bedD) {
                bedD = p.y[i] - box.min[1];
                bedN = Eigen::Vector3f(0.f, 1.f, 0.f);
                bedKs = bed.roughness;
                overTerrain = false;
            }
        }
        friction(i, bedD, bedN.x(), bedN.y(), bedN.z(), bedKs, overTerrain);
    }
}

std::size_t TerrainContact::guard(const Heightfield* terrain, const WallBox& box,
                                  Particles& p) const {
    const Index n = Index(p.size());
    const float R = m_params.radius, e = m_params.restitution;
    std::size_t corrected = 0;
    // reflect and damp the velocity's component into the surface (normal pointing out of it)
    auto reflect = [&](Index i, float nx, float ny, float nz) {
        const float un = p.vx[i] * nx + p.vy[i] * ny + p.vz[i] * nz;
        if (un < 0.f) {
            const float s = (1.f + e) * un;
            p.vx[i] -= s * nx;
            p.vy[i] -= s * ny;
            p.vz[i] -= s * nz;
        }
    };
#pragma omp parallel for schedule(static) reduction(+ : corrected) if (n >= 4096)
    for (Index i = 0; i < n; ++i) {
        bool fixed = false;
        if (box.enabled) {
            float* pos[3] = {&p.x[i], &p.y[i], &p.z[i]};
            for (int a = 0; a < 3; ++a) {
                float nrm[3] = {0.f, 0.f, 0.f};
                if (*pos[a] < box.min[a]) {
                    *pos[a] = box.min[a] + liftAbove(box.min[a], R);
                    nrm[a] = 1.f;
                } else if (*pos[a] > box.max[a]) {
                    *pos[a] = box.max[a] - liftAbove(box.max[a], R);
                    nrm[a] = -1.f;
                } else {
                    continue;
                }
                reflect(i, nrm[0], nrm[1], nrm[2]);
                fixed = true;
            }
        }
        if (terrain) {
            float ground;
            Eigen::Vector3f nrm;
            if (terrain->sample(p.x[i], p.z[i], ground, &nrm) && p.y[i] < ground) {
                p.y[i] = ground + liftAbove(ground, R);
                reflect(i, nrm.x(), nrm.y(), nrm.z());
                fixed = true;
            }
        }
        corrected += fixed ? 1 : 0;
    }
    return corrected;
}

std::size_t TerrainContact::countBelow(const Heightfield* terrain, const WallBox& box,
                                       const Particles& p) const {
    const Index n = Index(p.size());
    std::size_t below = 0;
#pragma omp parallel for schedule(static) reduction(+ : below) if (n >= 4096)
    for (Index i = 0; i < n; ++i) {
        bool under = false;
        if (box.enabled)
            under = p.x[i] < box.min[0] || p.x[i] > box.max[0] || p.y[i] < box.min[1] ||
                    p.y[i] > box.max[1] || p.z[i] < box.min[2] || p.z[i] > box.max[2];
        float ground;
        if (terrain && terrain->sample(p.x[i], p.z[i], ground) && p.y[i] < ground) under = true;
        below += under ? 1 : 0;
    }
    return below;
}

}  // namespace gisfluid
