#include "network_environment.h"

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "common/policy/policy_registry.h"
#include "proto/wire.h"

namespace skylane {

NetworkEnvironment::NetworkEnvironment(client::Client* client, DroneId mine,
                                       std::chrono::milliseconds step_timeout,
                                       std::string search_rule)
    : client_(client),
      mine_(mine),
      step_timeout_(step_timeout),
      search_rule_(std::move(search_rule)) {
  client_->set_stall_timeout(std::chrono::milliseconds(0));  // until the room has started
  client_->on_episode_start = [this](const wire::EpisodeStart& s) {
    Task t;
    t.starts.assign(s.starts().begin(), s.starts().end());
    t.goals.assign(s.goals().begin(), s.goals().end());
    tasks_[s.episode()] = std::move(t);
  };
  client_->on_step_result = [this](const wire::StepResult& r) {
    if (started_ && r.episode() == episode_) results_.push_back(r);
  };
  client_->on_policy_report = [this](const wire::PolicyReport& r) {
    spdlog::info("policy report from {}: {} version {} {}{}", r.from(), r.format(), r.version(),
                 r.accepted() ? "accepted" : "REJECTED",
                 r.detail().empty() ? "" : ": " + r.detail());
    reports_.push_back(r);
  };
}

bool NetworkEnvironment::Pump() {
  if (!heard_) {
    spdlog::info(
        "waiting for the room's first episode (it starts once every drone is claimed); then "
        "the server may be silent for at most {} ms",
        step_timeout_.count());
  }
  std::optional<client::DroneObservation> o = client_->NextObservation();
  if (!o) return false;
  if (!heard_) {
    heard_ = true;
    client_->set_stall_timeout(step_timeout_);
  }
  if (o->drone != mine_) return true;
  if (started_ && o->episode == episode_) {
    obs_ = std::move(o);
  } else {
    next_obs_ = std::move(o);
  }
  return true;
}

uint64_t NetworkEnvironment::WaitForNextEpisode() {
  // The first observation of an episode after the current one.
  while (!next_obs_ || (started_ && next_obs_->episode <= episode_)) {
    next_obs_.reset();
    if (!Pump()) throw std::runtime_error("the room closed while waiting for an episode");
  }
  return next_obs_->episode;
}

void NetworkEnvironment::Reset(const Task& task, const std::vector<bool>& controlled) {
  for (int i = 0; i < static_cast<int>(controlled.size()); ++i) {
    if (controlled[i] != (i == mine_)) {
      throw std::runtime_error("networked training flies exactly one drone (--method marl-sa)");
    }
  }
  WaitForNextEpisode();
  obs_ = std::move(next_obs_);
  next_obs_.reset();
  episode_ = obs_->episode;
  started_ = true;
  results_.clear();
  drones_ = obs_->drones;
  step_ = obs_->step;
  done_ = false;
  const auto it = tasks_.find(episode_);
  if (it != tasks_.end() && !(it->second == task)) {
    throw std::runtime_error(
        "room episode " + std::to_string(episode_) +
        " has another task than the learner's episode: start the room with the learner's "
        "--seed and a fresh episode counter (room episode k must be learner episode k)");
  }
  tasks_.erase(tasks_.begin(), tasks_.upper_bound(episode_));
}

StepResult NetworkEnvironment::Step(const std::vector<NodeId>& actions) {
  if (done_) throw std::logic_error("NetworkEnvironment::Step after the episode ended");
  if (results_.empty()) {
    if (obs_) {
      client_->Act(*obs_, actions.at(mine_));
      obs_.reset();
    }
    while (results_.empty()) {
      if (!Pump()) throw std::runtime_error("the room closed mid-episode");
    }
  }
  const wire::StepResult r = std::move(results_.front());
  results_.pop_front();
  drones_ = wire::FromWire(r.drones());
  step_ = r.step();
  StepResult out = wire::FromWire(r);
  done_ = out.terminated || out.truncated;
  return out;
}

void NetworkEnvironment::SetOthersPolicy(const std::string& format, const std::string& bytes,
                                         int version) {
  if (bytes.empty()) {
    client_->SendPolicyUpdate(kSearchPolicyFormat, static_cast<uint64_t>(version), search_rule_);
  } else {
    client_->SendPolicyUpdate(format, static_cast<uint64_t>(version), bytes);
  }
  spdlog::info("sent policy update {} version {} ({} bytes)",
               bytes.empty() ? kSearchPolicyFormat : format, version, bytes.size());
}

}  // namespace skylane
