#include "number_list.h"

#include <charconv>
#include <cmath>

#include "error.h"

namespace ti::core {

std::vector<double> parse_number_list(const std::string& text, std::size_t count,
                                      const std::string& subject, const std::string& fields,
                                      double max_abs, const std::string& limit) {
  static const char* const kWords[] = {"zero", "one", "two",   "three", "four",
                                       "five", "six", "seven", "eight", "nine"};
  const std::string how_many = count < 10 ? kWords[count] : std::to_string(count);
  const std::string head = subject + " '" + text + "': ";
  std::vector<double> v;
  const char* pos = text.data();
  const char* const end = text.data() + text.size();
  auto skip_blanks = [&] {
    while (pos < end && (*pos == ' ' || *pos == '\t'))
      ++pos;
  };
  for (std::size_t i = 0; i < count; ++i) {
    skip_blanks();
    if (pos < end && *pos == '+')
      ++pos;
    double x = 0;
    const auto [next, ec] = std::from_chars(pos, end, x);
    if (ec != std::errc() || !std::isfinite(x) || std::abs(x) > max_abs)
      throw Error(head + "number " + std::to_string(i + 1) + " of " + how_many + " (" + fields +
                  ") is missing" +
                  (limit.empty() ? " or not a finite number"
                                 : ", not a finite number, or beyond " + limit));
    v.push_back(x);
    pos = next;
    skip_blanks();
    if (i + 1 < count) {
      if (pos >= end || *pos != ',')
        throw Error(head + "needs " + how_many + " comma-separated numbers (" + fields + ")");
      ++pos;
    }
  }
  if (pos != end)
    throw Error(head + "unexpected text after number " + std::to_string(count));
  return v;
}

}  // namespace ti::core
