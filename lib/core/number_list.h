// Comma-separated numbers in a property string ("-1,0,-1,1,2.5,1"), read the same in every
// locale (std::from_chars): exactly `count` finite numbers, blanks around them and a leading '+'
// allowed.
//
// Thread-safety: a pure function.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace ti::core {

// Throws core::Error naming `subject`, the text and what is wrong, e.g. "crop box '1,2,3': needs
// six comma-separated numbers (xmin,ymin,zmin,xmax,ymax,zmax)". `fields` names the numbers;
// a number whose magnitude exceeds `max_abs` is refused too, said as "beyond <limit>".
std::vector<double> parse_number_list(const std::string& text, std::size_t count,
                                      const std::string& subject, const std::string& fields,
                                      double max_abs = std::numeric_limits<double>::infinity(),
                                      const std::string& limit = "");

}  // namespace ti::core
