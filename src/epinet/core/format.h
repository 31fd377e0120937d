// printf-style formatting into a std::string (the one formatter of summaries, overlays and
// messages).
#pragma once

#include <string>

namespace epinet {

std::string Format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace epinet
