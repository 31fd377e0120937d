// Learns the paper's point mass through the installed library and checks the result against
// the known-model optimum: prints "<version> <status> <W_rel_err>" and exits 0 on success.
#include <epinet/epinet.h>

#include <cstdio>

int main() {
  epinet::Config config;  // the paper's point mass, seed 1
  const epinet::Settings settings = epinet::Resolve(config);
  const epinet::LearnReport report = epinet::RunLearn(settings);
  std::printf("%s %s %.3g\n", epinet::version().c_str(), epinet::ToString(report.learn.status), report.W_rel_err);
  return report.learn.status == epinet::LearnStatus::kConverged && report.W_rel_err < 1e-8 ? 0 : 1;
}
