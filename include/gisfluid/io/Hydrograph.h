#pragma once
/// @file Hydrograph.h
/// A source's discharge over time from a CSV file: rows `time_s,discharge_m3s` (a header line
/// naming the columns is allowed, as are blank lines and # comments). Times strictly increase,
/// discharges are finite and >= 0, at least two rows. Q(t) is linear between rows and 0 outside.
#include <cstddef>
#include <string>
#include <vector>

namespace gisfluid::io {

/// A hydrograph file is at most this large (a year at one row a second is ~600 MB; a day's ~2 MB).
constexpr std::size_t kMaxHydrographBytes = std::size_t(64) << 20;

/// Throws InputError naming the file and line of the first bad row.
void readHydrograph(const std::string& path, std::vector<double>& time, std::vector<double>& discharge);

}  // namespace gisfluid::io
