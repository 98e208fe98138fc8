#!/usr/bin/env python3
"""Makes data/jacksboro_landcover_wgs84.tif: a land-cover-like RGB image of the Jacksboro Fault
DEM, rendered from the DEM itself (no imagery can be downloaded here), in the DEM's own
geographic CRS (EPSG:4326), so that the UTM scene drapes it through a reprojection.

Classes from elevation and slope: valley floors (low, gentle) are fields in a patchwork of
greens and tans, slopes forest (dark green, mottled), ridge tops lighter woodland, the steepest
faces bare rock; all times a hillshade (sun from the north-west), upsampled x2 for detail.
Deterministic (fixed seed). Usage: /usr/bin/python3 scripts/make_imagery.py [OUT.tif]
"""
import sys

import numpy as np
from osgeo import gdal

src = gdal.Open("data/jacksboro_fault_dem_wgs84.tif")
z = src.GetRasterBand(1).ReadAsArray().astype(np.float64)
gt = list(src.GetGeoTransform())
k = 2  # upsampling
z = np.kron(z, np.ones((k, k)))
# smooth the blocky upsampling a little (3x3 box, twice)
for _ in range(2):
    p = np.pad(z, 1, mode="edge")
    z = sum(p[1 + dy:1 + dy + z.shape[0], 1 + dx:1 + dx + z.shape[1]] for dy in (-1, 0, 1) for dx in (-1, 0, 1)) / 9.0
gt[1] /= k
gt[5] /= k
# metres per pixel (latitude ~36.4 N)
lat = np.radians(gt[3] + gt[5] * z.shape[0] / 2)
mx = abs(gt[1]) * 111320.0 * np.cos(lat)
my = abs(gt[5]) * 110540.0
gy, gx = np.gradient(z, my, mx)
slope = np.degrees(np.arctan(np.hypot(gx, gy)))
# hillshade: sun from the north-west, 45 degrees up
az, alt = np.radians(315.0), np.radians(45.0)
nx, ny, nz = -gx, gy, np.ones_like(z)  # x east, y north (rows run south: gy sign flipped)
n = np.sqrt(nx ** 2 + ny ** 2 + nz ** 2)
sun = np.array([np.sin(az) * np.cos(alt), np.cos(az) * np.cos(alt), np.sin(alt)])
shade = np.clip((nx * sun[0] + ny * sun[1] + nz * sun[2]) / n, 0, 1)

rng = np.random.default_rng(20)
h, w = z.shape
def noise(scale):
    """smooth value noise: random values on a coarse grid, bilinearly upsampled"""
    gh, gw = h // scale + 2, w // scale + 2
    g = rng.random((gh, gw))
    yy, xx = np.mgrid[0:h, 0:w] / scale
    y0, x0 = yy.astype(int), xx.astype(int)
    fy, fx = yy - y0, xx - x0
    return (g[y0, x0] * (1 - fx) * (1 - fy) + g[y0, x0 + 1] * fx * (1 - fy) + g[y0 + 1, x0] * (1 - fx) * fy
            + g[y0 + 1, x0 + 1] * fx * fy)

mottle = 0.75 + 0.5 * noise(6)
# fields: a patchwork of rectangles (12 px blocks, random crop colours)
crops = np.array([[0.56, 0.66, 0.30], [0.74, 0.70, 0.44], [0.45, 0.58, 0.26], [0.80, 0.76, 0.52], [0.62, 0.70, 0.36]])
bi = (np.arange(h)[:, None] // 12) * 1000 + (np.arange(w)[None, :] // 17)
field = crops[(bi * 2654435761 % 2 ** 32) % len(crops)]
forest = np.array([0.16, 0.33, 0.15])[None, None, :] * mottle[..., None]
wood = np.array([0.36, 0.46, 0.25])[None, None, :] * mottle[..., None]
rock = np.array([0.58, 0.55, 0.50])[None, None, :] * (0.9 + 0.2 * noise(3))[..., None]
lo, hi = np.percentile(z, 5), np.percentile(z, 99)
t = (z - lo) / (hi - lo)
rgb = forest.copy()
rgb = np.where(((t > 0.72) & (slope < 14))[..., None], wood, rgb)
valley = (t < 0.22 + 0.08 * noise(20)) & (slope < 7)
rgb = np.where(valley[..., None], field, rgb)
rgb = np.where((slope > 30)[..., None], rock, rgb)
rgb = rgb * (0.45 + 0.75 * shade)[..., None]
img = np.clip(rgb * 255, 0, 255).astype(np.uint8)

out = sys.argv[1] if len(sys.argv) > 1 else "data/jacksboro_landcover_wgs84.tif"
drv = gdal.GetDriverByName("GTiff")
ds = drv.Create(out, w, h, 3, gdal.GDT_Byte, ["COMPRESS=JPEG", "JPEG_QUALITY=80", "PHOTOMETRIC=YCBCR", "TILED=YES"])
ds.SetGeoTransform(gt)
ds.SetProjection(src.GetProjection())
for b in range(3):
    ds.GetRasterBand(b + 1).WriteArray(img[..., b])
ds.FlushCache()
ds = None
print(out, w, "x", h)
