#include "gisfluid/io/Hydrograph.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/FileGuard.h"
#include "gisfluid/io/NumberList.h"

namespace gisfluid::io {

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
            throw InputError(where + ": time " + std::to_string(v[0]) + " s does not come after " +
                             std::to_string(time.back()) + " s");
        if (v[0] < 0.0) throw InputError(where + ": time must be >= 0 s");
        if (v[1] < 0.0) throw InputError(where + ": discharge must be >= 0 m^3/s");
        time.push_back(v[0]);
        discharge.push_back(v[1]);
    }
    if (time.size() < 2)
        throw InputError("hydrograph " + path + ": needs at least two rows time_s,discharge_m3s (has " +
                         std::to_string(time.size()) + ")");
}

}  // namespace gisfluid::io
