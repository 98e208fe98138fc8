#pragma once
/// @file Hydrograph.h
/// A source's discharge over time from a CSV file: rows `time_s,discharge_m3s` (a header line
/// naming the columns is allowed, as are blank lines and # comments). Times strictly increase
/// within [0, kMaxScheduleSeconds], discharges lie in [0, kMaxDischarge], at least two rows. Q(t)
/// is linear between rows and 0 outside.
#include <cstddef>
#include <string>
#include <vector>

namespace gisfluid::io {

/// A hydrograph file is at most this large (a year at one row a second is ~600 MB; a day's ~2 MB).
constexpr std::size_t kMaxHydrographBytes = std::size_t(64) << 20;

/// A source's discharge (m^3/s), constant (sources[].discharge) or a hydrograph's row: 10^7, the
/// Amazon's mouth fifty times over.
constexpr double kMaxDischarge = 1e7;
/// A source's start and its hydrograph's times (s): 10^12, thirty thousand years.
constexpr double kMaxScheduleSeconds = 1e12;

/// Throws InputError naming the file and line of the first bad row.
void readHydrograph(const std::string& path, std::vector<double>& time, std::vector<double>& discharge);

}  // namespace gisfluid::io
