#include "epinet/setup/settings.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "epinet/learning/quadratic_features.h"

namespace epinet {
namespace {

[[noreturn]] void Fail(const std::string& msg) { throw ConfigError(msg); }

}  // namespace

double MemoryLimitBytes() {
  if (const char* env = std::getenv("EPINET_MAX_MEMORY_GB"); env && *env) {
    char* end = nullptr;
    const double gb = std::strtod(env, &end);
    if (end == env || *end != '\0' || !(gb > 0) || !std::isfinite(gb))
      Fail(std::string("EPINET_MAX_MEMORY_GB must be a positive number of gigabytes, got \"") + env + "\"");
    return gb * 1e9;
  }
  return kDefaultMemoryLimitGB * 1e9;
}

int Settings::feature_count() const { return FeatureCount(state_dim() + n); }

const char* ToString(InitialPolicy w) {
  switch (w) {
    case InitialPolicy::kZero: return "zero";
    case InitialPolicy::kNominal: return "nominal";
    case InitialPolicy::kPaper: return "paper";
    case InitialPolicy::kMatrix: return "matrix";
  }
  return "unknown";
}

std::vector<double> ExpandWeights(const std::vector<double>& v, const Eigen::VectorXd& defaults,
                                  const std::string& key, const std::string& what) {
  const size_t size = static_cast<size_t>(defaults.size());
  if (v.empty()) return std::vector<double>(defaults.data(), defaults.data() + size);
  if (v.size() == 1) return std::vector<double>(size, v[0]);
  if (v.size() != size)
    Fail("config key \"" + key + "\" has " + std::to_string(v.size()) + " entries, expected 1 or " +
         std::to_string(size) + " (" + what + ")");
  return v;
}

void CheckCommonSettings(const Settings& s, const ResolveOptions& options, const std::string& size_note) {
  if (!(s.dt > 0)) Fail("dt must be positive, got " + json(s.dt).dump());
  if (!(s.gamma > 0 && s.gamma <= 1)) Fail("gamma must lie in (0, 1], got " + json(s.gamma).dump());
  if (!(s.sigma2 >= 0)) Fail("sigma2 must be non-negative, got " + json(s.sigma2).dump());
  if (!(s.tol > 0)) Fail("tol must be positive, got " + json(s.tol).dump());
  if (!(s.divergence_bound > 0)) Fail("divergence_bound must be positive, got " + json(s.divergence_bound).dump());
  if (!(s.fall_angle_deg > 0)) Fail("fall_angle must be positive (degrees), got " + json(s.fall_angle_deg).dump());
  if (s.T < 1) Fail("T must be a positive episode length, got " + std::to_string(s.T));
  const int p = s.feature_count();
  if (s.T < p && !options.allow_underdetermined)
    Fail("T = " + std::to_string(s.T) + " is below the number of unknowns p = " + std::to_string(p) + size_note +
         ": the regression would be under-determined");
  if (s.W0 == InitialPolicy::kMatrix && (s.W0_matrix.rows() != s.n || s.W0_matrix.cols() != s.state_dim()))
    Fail("W0 has shape " + std::to_string(s.W0_matrix.rows()) + "×" + std::to_string(s.W0_matrix.cols()) +
         ", expected n × n' = " + std::to_string(s.n) + "×" + std::to_string(s.state_dim()));
  if (!(s.strategy.anneal.gamma0 >= 0 && s.strategy.anneal.gamma0 <= s.gamma))
    Fail("gamma0 must lie in (0, gamma] (0 = chosen from data), got " + json(s.strategy.anneal.gamma0).dump());
  if (s.strategy.kind == Strategy::kReuse && s.strategy.recover_enabled())
    Fail("\"recover\" is offered with strategy \"anneal\" or \"paper\", not \"reuse\"");
  if (s.strategy.kind == Strategy::kReuse) {
    const int E = s.strategy.reuse.episode_length > 0 ? s.strategy.reuse.episode_length : s.T;
    if (E * s.strategy.reuse.batch < p)
      Fail("reuse: batch × episode_length = " + std::to_string(E * s.strategy.reuse.batch) +
           " is below the number of unknowns p = " + std::to_string(p));
    if (s.strategy.reuse.batch > s.strategy.reuse.max_episodes)
      Fail("reuse: batch must not exceed " + std::to_string(s.strategy.reuse.max_episodes) + " episodes");
  }
  {
    // The regression is a rows × p matrix, copied once by the QR solve (docs/method.md §2).
    const int E = s.strategy.kind == Strategy::kReuse && s.strategy.reuse.episode_length > 0
                      ? s.strategy.reuse.episode_length * s.strategy.reuse.batch
                      : s.T;
    const double rows = std::max<double>(s.T, E);
    const double bytes = 2.0 * rows * p * sizeof(double) + 4.0 * double(p) * p * sizeof(double);
    const double limit = MemoryLimitBytes();
    if (bytes > limit)
      Fail("the regression would need about " + std::to_string(static_cast<long long>(std::ceil(bytes / 1e9))) +
           " GB (T = " + std::to_string(s.T) + " rows x p = " + std::to_string(p) + " unknowns), above the limit of " +
           std::to_string(static_cast<long long>(limit / 1e9)) + " GB (set EPINET_MAX_MEMORY_GB to raise it)");
  }
  if (s.lesion) {
    std::set<int> seen;
    for (int u : s.lesion->units) {
      if (u < 0 || u >= s.n)
        Fail("lesion unit " + std::to_string(u) + " is out of range [0, " + std::to_string(s.n) + ")");
      if (!seen.insert(u).second) Fail("lesion unit " + std::to_string(u) + " is listed twice");
    }
  }
}

}  // namespace epinet
