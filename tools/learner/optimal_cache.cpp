#include "optimal_cache.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "common/core/file_read.h"
#include "common/core/stats.h"
#include "common/learn/dqn_weights.h"
#include "common/solver/optimal_solver.h"
#include "common/solver/optimum_comparison.h"

namespace skylane::learner {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr uint64_t kMaxOptimalCacheBytes = uint64_t{64} << 20;  // refused (and re-solved) above

// Optimal team costs of the evaluation tasks, cached in DIR/optimal_<key>.json.
OptimalEval SolveOptimal(const std::shared_ptr<const ShortestPaths>& paths,
                         const std::vector<Task>& tasks, const WorldConfig& world,
                         const fs::path& cache_file, double time_limit_ms) {
  OptimalEval out;
  if (fs::exists(cache_file)) {
    try {
      const json j = json::parse(
          ReadRegularFile(cache_file.string(), kMaxOptimalCacheBytes, "optimal-cost cache"));
      if (j.at("episodes").get<size_t>() == tasks.size()) {
        out.cost = j.at("cost").get<std::vector<int>>();
        out.median_ms = j.at("median_ms");
        for (int c : out.cost) out.solved += c >= 0;
        return out;
      }
    } catch (const std::exception& e) {
      spdlog::warn("{}: ignoring unreadable cache ({})", cache_file.string(), e.what());
    }
  }
  SolverOptions so;
  so.vanish_at_goal = world.vanish_at_goal;
  so.time_limit_ms = time_limit_ms;
  OptimalSolver solver(paths, so);
  std::vector<double> ms;
  auto t0 = std::chrono::steady_clock::now();
  for (size_t k = 0; k < tasks.size(); ++k) {
    const SolveResult r = solver.Solve(tasks[k]);
    out.cost.push_back(r.solved() ? r.cost : kUnsolvedCost);
    out.solved += r.solved();
    ms.push_back(r.ms);
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (k % 200 == 199)
      spdlog::info("optimal solver: {}/{} tasks, {:.1f}s", k + 1, tasks.size(), el);
  }
  out.median_ms = Median(ms);
  json j{{"episodes", tasks.size()}, {"cost", out.cost}, {"median_ms", out.median_ms}};
  WriteFileAtomically(cache_file.string(), j.dump());
  return out;
}

}  // namespace skylane::learner
