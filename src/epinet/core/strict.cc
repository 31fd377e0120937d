#include "epinet/core/strict.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <set>

#include "epinet/core/error.h"

namespace epinet {
namespace {

std::string Quoted(const std::string& s) { return "\"" + s + "\""; }

}  // namespace

long long ParseInteger(const std::string& text, const std::string& what, long long lo, long long hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (text.empty()) throw ConfigError(what + " must be an integer in " + range + ", got an empty string");
  size_t i = 0;
  if (text[0] == '-' || text[0] == '+') i = 1;
  if (i == text.size() || !std::all_of(text.begin() + static_cast<long>(i), text.end(),
                                       [](char c) { return c >= '0' && c <= '9'; }))
    throw ConfigError(what + " must be an integer in " + range + ", got " + Quoted(text));
  errno = 0;
  const long long v = std::strtoll(text.c_str(), nullptr, 10);
  if (errno == ERANGE || v < lo || v > hi)
    throw ConfigError(what + " must be an integer in " + range + ", got " + text);
  return v;
}

double ParseReal(const std::string& text, const std::string& what) {
  if (text.empty()) throw ConfigError(what + " must be a number, got an empty string");
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || std::isspace(static_cast<unsigned char>(text[0])))
    throw ConfigError(what + " must be a number, got " + Quoted(text));
  if (!std::isfinite(v) || (errno == ERANGE && std::abs(v) > 1.0))
    throw ConfigError(what + " must be a finite number, got " + text);
  return v;
}

std::vector<std::string> ParseNameList(const std::string& text, const std::string& what) {
  if (text.empty()) throw ConfigError(what + " must name at least one item, got an empty string");
  std::vector<std::string> items;
  std::set<std::string> seen;
  size_t begin = 0;
  for (;;) {
    const size_t comma = text.find(',', begin);
    const std::string item = text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    if (item.empty()) throw ConfigError(what + " has an empty item in " + Quoted(text));
    if (!seen.insert(item).second) throw ConfigError(what + " lists " + Quoted(item) + " twice");
    items.push_back(item);
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return items;
}

void ParseShard(const std::string& text, const std::string& what, int& index_from_1, int& count, int max_count) {
  const std::string expect = what + " must be K/N with 1 <= K <= N, got " + Quoted(text);
  const size_t slash = text.find('/');
  if (slash == std::string::npos || text.find('/', slash + 1) != std::string::npos) throw ConfigError(expect);
  const std::string k = text.substr(0, slash), n = text.substr(slash + 1);
  auto digits = [](const std::string& s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  if (!digits(k) || !digits(n) || k.size() > 9 || n.size() > 9) throw ConfigError(expect);
  const long long K = std::stoll(k), N = std::stoll(n);
  if (N < 1 || K < 1 || K > N) throw ConfigError(expect);
  if (N > max_count) throw ConfigError(what + ": at most " + std::to_string(max_count) + " shards, got " + n);
  index_from_1 = static_cast<int>(K);
  count = static_cast<int>(N);
}

std::string ClosestName(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_d = std::string::npos;
  for (const std::string& c : candidates) {
    // Levenshtein distance, one row at a time.
    std::vector<size_t> row(c.size() + 1);
    for (size_t j = 0; j <= c.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= word.size(); ++i) {
      size_t diag = row[0];
      row[0] = i;
      for (size_t j = 1; j <= c.size(); ++j) {
        const size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (word[i - 1] == c[j - 1] ? 0 : 1)});
        diag = up;
      }
    }
    if (row[c.size()] < best_d) {
      best_d = row[c.size()];
      best = c;
    }
  }
  return best_d <= std::max<size_t>(2, word.size() / 3) ? best : std::string();
}

}  // namespace epinet
