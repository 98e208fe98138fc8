#include "gisfluid/io/Hydrograph.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/FileGuard.h"
#include "gisfluid/io/NumberList.h"

namespace gisfluid::io {
namespace {

std::string number(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.10g", v);
    return text;
}

}  // namespace

void readHydrograph(const std::string& path, std::vector<double>& time, std::vector<double>& discharge) {
    std::istringstream f(readTextInput("hydrograph", path, kMaxHydrographBytes));
    time.clear();
    discharge.clear();
    std::string line;
    int lineNo = 0;
    bool headerSeen = false;
    while (std::getline(f, line)) {
        ++lineNo;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        const std::size_t first = line.find_first_not_of(" \t");
        if (first == std::string::npos || line[first] == '#') continue;
        const std::string where = "hydrograph " + path + ":" + std::to_string(lineNo);
        if (!headerSeen && time.empty() && std::isalpha(static_cast<unsigned char>(line[first]))) {
            headerSeen = true;  // time_s,discharge_m3s
            continue;
        }
        const std::vector<double> v = parseNumberList(line, where, "time_s,discharge_m3s", 2, 2);
        if (!time.empty() && !(v[0] > time.back()))
            throw InputError(where + ": time " + number(v[0]) + " s does not come after " + number(time.back()) + " s");
        if (!(v[0] >= 0.0 && v[0] <= kMaxScheduleSeconds))
            throw InputError(where + ": time must be in [0, " + number(kMaxScheduleSeconds) + "] s (got " + number(v[0]) + ")");
        // (a discharge of 1e303 overflowed the emission's particle count: tests/fuzz/fuzz_hydrograph.cpp)
        if (!(v[1] >= 0.0 && v[1] <= kMaxDischarge))
            throw InputError(where + ": discharge must be in [0, " + number(kMaxDischarge) + "] m^3/s (got " +
                             number(v[1]) + ")");
        time.push_back(v[0]);
        discharge.push_back(v[1]);
    }
    if (time.size() < 2)
        throw InputError("hydrograph " + path + ": needs at least two rows time_s,discharge_m3s (has " +
                         std::to_string(time.size()) + ")");
}

}  // namespace gisfluid::io
