#include "gisfluid/io/NumberList.h"

#include <cctype>
#include <cmath>
#include <sstream>

#include "gisfluid/core/Error.h"

namespace gisfluid::io {

std::vector<double> parseNumberList(const std::string& text, const std::string& what,
                                    const std::string& expected, std::size_t minCount,
                                    std::size_t maxCount) {
    std::vector<double> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        std::size_t used = 0;
        double d = 0.0;
        try {
            d = std::stod(item, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
        if (item.empty() || used != item.size() || !std::isfinite(d))
            throw InputError(what + ": '" + item + "' is not a number (expected " + expected + ")");
        v.push_back(d);
    }
    if (!text.empty() && text.back() == ',')
        throw InputError(what + ": trailing ',' (expected " + expected + ")");
    if (v.size() < minCount || v.size() > maxCount) throw InputError(what + ": expected " + expected);
    return v;
}

}  // namespace gisfluid::io
