#include "epinet/core/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace epinet {

ProgressBar::ProgressBar(std::string label, long long total, std::string unit, bool enabled)
    : label_(std::move(label)), unit_(std::move(unit)), total_(std::max(0LL, total)),
      active_(enabled && ::isatty(2) == 1), start_(std::chrono::steady_clock::now()) {}

ProgressBar::~ProgressBar() { Finish(); }

std::string ProgressBar::FormatSeconds(double s) {
  char b[32];
  if (!(s >= 0)) return "?";
  if (s < 90)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 5400)
    std::snprintf(b, sizeof b, "%.1f min", s / 60);
  else
    std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  return b;
}

std::string ProgressBar::Line(const std::string& label, long long done, long long total, const std::string& unit,
                              double elapsed_s, const std::string& note) {
  constexpr int kWidth = 24;
  const double frac = total > 0 ? std::min(1.0, static_cast<double>(done) / total) : 1.0;
  const int filled = static_cast<int>(frac * kWidth);
  std::string bar = "[" + std::string(filled, '#') + std::string(kWidth - filled, '.') + "]";
  char counts[96];
  std::snprintf(counts, sizeof counts, " %3.0f%% %lld/%lld %s", 100 * frac, done, total, unit.c_str());
  // Rate-based: the remaining items at the mean rate so far (unknown before the first item).
  std::string eta = "?";
  if (done >= total) eta = "0 s";
  else if (done > 0 && elapsed_s > 0) eta = FormatSeconds(elapsed_s / done * (total - done));
  return label + " " + bar + counts + ", " + FormatSeconds(elapsed_s) + " elapsed, ETA " + eta +
         (note.empty() ? "" : "  " + note);
}

void ProgressBar::Update(long long done, const std::string& note) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  done_ = std::max(done_, std::min(done, total_));
  DrawLocked(note);
}

void ProgressBar::Update(long long done, long long total, const std::string& note) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  total_ = std::max(0LL, total);
  done_ = std::max(done_, std::min(done, total_));
  DrawLocked(note);
}

void ProgressBar::Tick(const std::string& note) {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  done_ = std::min(done_ + 1, total_);
  DrawLocked(note);
}

void ProgressBar::DrawLocked(const std::string& note) {
  if (finished_) return;
  const auto now = std::chrono::steady_clock::now();
  if (done_ < total_ && drawn_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  drawn_ = true;
  last_draw_ = now;
  const double el = std::chrono::duration<double>(now - start_).count();
  std::string line = Line(label_, done_, total_, unit_, el, note);
  if (line.size() > 119) line.resize(119);
  // Back to the line start, the text, then clear to the end of the line.
  std::fprintf(stderr, "\r%s\033[K", line.c_str());
  std::fflush(stderr);
}

void ProgressBar::Finish() {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (!drawn_) return;
  std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

}  // namespace epinet
