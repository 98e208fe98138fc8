#pragma once
/// @file Hydrograph.h
/// A source's discharge over time from a CSV file: rows `time_s,discharge_m3s` (a header line
/// naming the columns is allowed, as are blank lines and # comments). Times strictly increase,
/// discharges are finite and >= 0, at least two rows. Q(t) is linear between rows and 0 outside.
#include <string>
#include <vector>

namespace gisfluid::io {

/// Throws InputError naming the file and line of the first bad row.
void readHydrograph(const std::string& path, std::vector<double>& time, std::vector<double>& discharge);

}  // namespace gisfluid::io
