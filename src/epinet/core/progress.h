// A progress bar for long commands: one line on stderr, redrawn in place, with the fraction
// done, the elapsed time and a rate-based ETA (the work left at the average rate so far).
// It draws only when stderr is a terminal and the command was not asked to be quiet, so
// redirected or captured output (pipes, files, the tests) is byte-identical with or without it.
#pragma once

#include <chrono>
#include <mutex>
#include <string>

namespace epinet {

class ProgressBar {
 public:
  // `label` names the work ("reproduce", "render"), `unit` its items ("runs", "frames").
  // Active when `enabled` and stderr is a terminal (isatty).
  ProgressBar(std::string label, long long total, std::string unit, bool enabled = true);
  ~ProgressBar();  // Finish()
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  // `done` of `total` items are finished; `note` (e.g. the item in progress) follows the
  // counts. Thread-safe; redraws at most ten times a second (and always at the end).
  void Update(long long done, const std::string& note = "");
  // As Update, with the total known only now (a callback that reports both).
  void Update(long long done, long long total, const std::string& note);
  // One more item done.
  void Tick(const std::string& note = "");
  // Ends the line (once); later updates draw nothing.
  void Finish();
  bool active() const { return active_; }

  // "42 s", "3.5 min", "1.2 h".
  static std::string FormatSeconds(double s);
  // The bar's text for `done` of `total` after `elapsed_s` (what Update draws, without "\r").
  static std::string Line(const std::string& label, long long done, long long total, const std::string& unit,
                          double elapsed_s, const std::string& note);

 private:
  void DrawLocked(const std::string& note);
  std::string label_, unit_;
  long long total_ = 0, done_ = 0;
  bool active_ = false, finished_ = false, drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
};

}  // namespace epinet
