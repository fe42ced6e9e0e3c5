#include "python_policy.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/core/file_read.h"
#include "common/drp/drp_map.h"
#include "common/drp/drp_planner.h"
#include "recording.h"

namespace skylane::drp {
namespace {

std::string EnvOr(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::string(v) : fallback;
}

// Runs argv with PYTHONPATH prefixed by python_dir; returns the exit status (-1: no process).
int Run(const std::vector<std::string>& argv, const std::string& python_dir) {
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    const std::string old = EnvOr("PYTHONPATH", "");
    const std::string path = old.empty() ? python_dir : python_dir + ":" + old;
    setenv("PYTHONPATH", path.c_str(), 1);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace

bool IsPythonPolicy(const std::string& policy) {
  return policy.size() > 3 && policy.compare(policy.size() - 3, 3, ".py") == 0;
}

Score RunPythonScore(const std::vector<Problem>& problems, const std::string& problems_path,
                     const ScoreOptions& options, bool want_actions) {
  const std::string python = EnvOr("SKYLANE_PYTHON", SKYLANE_PYTHON_EXECUTABLE);
  const std::string python_dir = EnvOr("SKYLANE_PYTHON_DIR", SKYLANE_PYTHON_PACKAGE_DIR);
  char out_template[] = "/tmp/skylane-drp-score-XXXXXX";
  const int fd = mkstemp(out_template);
  if (fd < 0) throw std::runtime_error("cannot create a temporary file for the Python score");
  close(fd);
  const std::string out_path = out_template;
  const std::unique_ptr<const char, void (*)(const char*)> remove_out(
      out_template, [](const char* p) { std::remove(p); });
  std::vector<std::string> argv = {python,
                                   "-m",
                                   "skylane.drp.score",
                                   "--policy",
                                   options.policy,
                                   "--problems",
                                   problems_path,
                                   "--maps",
                                   options.maps_dir,
                                   "--episodes",
                                   std::to_string(options.episodes),
                                   "--json-out",
                                   out_path};
  if (want_actions) argv.push_back("--actions");
  const int status = Run(argv, python_dir);
  if (status != 0) {
    throw std::runtime_error("policy " + options.policy + ": " + python +
                             " -m skylane.drp.score exited with status " + std::to_string(status) +
                             " (PYTHONPATH " + python_dir + ")");
  }
  const std::string text = ReadRegularFile(out_path, kMaxDrpFileBytes, "Python score");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("policy " + options.policy +
                             ": the Python score is not JSON: " + e.what());
  }
  const nlohmann::json& lines = j.at("Score");
  if (lines.size() != problems.size()) {
    throw std::runtime_error("policy " + options.policy + ": the Python score has " +
                             std::to_string(lines.size()) + " problems, expected " +
                             std::to_string(problems.size()));
  }
  std::map<std::string, std::unique_ptr<DrpFlights>> flights;
  const DrpConfig drp;  // the challenge's speed
  Score score;
  for (size_t k = 0; k < problems.size(); ++k) {
    const Problem& p = problems[k];
    const nlohmann::json& l = lines[k];
    auto& f = flights[p.map];
    if (!f) {
      f = std::make_unique<DrpFlights>(LoadDrpMapNamed(options.maps_dir, p.map, drp.speed).graph,
                                       drp.speed);
    }
    ProblemScore ps;
    ps.problem = p;
    ps.runtime = l.at("runtime").get<double>();
    ps.distance = l.at("distance").get<double>();
    ps.time_step = l.at("time_step").get<double>();
    ps.goal_rate = l.at("goal_rate").get<double>();
    ps.goal_count = l.at("goal_count").get<int>();
    ps.subtotal_cost = l.at("subtotal_cost").get<double>();
    ps.collision_episodes = l.at("collision_episodes").get<int>();
    if (l.contains("actions")) ps.actions = l["actions"].get<std::vector<std::vector<NodeId>>>();
    ps.lower_bound = DrpLowerBound(*f, p.starts, p.goals);
    score.final_cost += ps.subtotal_cost;
    score.lower_bound += ps.lower_bound;
    score.problems.push_back(std::move(ps));
  }
  return score;
}

}  // namespace skylane::drp
