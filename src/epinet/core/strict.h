// Strict parsing of user-supplied text (flags, list items): the whole text must be the value,
// integers are range-checked before they are narrowed, reals must be finite, lists have no
// empty or repeated items. Every failure is a ConfigError whose one-line message names `what`
// (the flag or key) and the offending text.
#pragma once

#include <string>
#include <vector>

namespace epinet {

// A decimal integer in [lo, hi].  @throws ConfigError.
long long ParseInteger(const std::string& text, const std::string& what, long long lo, long long hi);
// A finite real number (strtod syntax, no trailing text).  @throws ConfigError.
double ParseReal(const std::string& text, const std::string& what);
// "a,b,c" → {a, b, c}; refuses an empty list, empty items and repeated items.
// @throws ConfigError.
std::vector<std::string> ParseNameList(const std::string& text, const std::string& what);
// "K/N" with 1 <= K <= N <= max_count, both plain decimal integers.  @throws ConfigError.
void ParseShard(const std::string& text, const std::string& what, int& index_from_1, int& count,
                int max_count = 1000000);

// The candidate closest to `word` by edit distance, or "" when none is close (for "did you
// mean" hints).
std::string ClosestName(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace epinet
