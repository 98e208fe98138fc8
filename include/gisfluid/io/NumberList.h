#pragma once
/// @file NumberList.h
/// Comma-separated numbers of a command-line value (--source X,Y[,Q], --region, --source-lonlat).
#include <string>
#include <vector>

namespace gisfluid::io {

/// Parses "a,b,c" into finite numbers. Throws InputError "<what>: 'item' is not a number
/// (expected <expected>)" for an empty, non-numeric or non-finite item or a trailing comma, and
/// "<what>: expected <expected>" when the count is outside [minCount, maxCount].
std::vector<double> parseNumberList(const std::string& text, const std::string& what,
                                    const std::string& expected, std::size_t minCount,
                                    std::size_t maxCount);

}  // namespace gisfluid::io
