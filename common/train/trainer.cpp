#include "common/train/trainer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "common/core/rules.h"
#include "common/core/task.h"
#include "common/learn/byte_io.h"
#include "common/learn/dqn_metadata.h"
#include "common/learn/dqn_policy.h"
#include "common/solver/best_response.h"

namespace skylane {

Trainer::Trainer(std::shared_ptr<const ShortestPaths> paths, TrainerConfig config,
                 TrainingEnvironment* env)
    : paths_(std::move(paths)),
      config_(std::move(config)),
      env_(env),
      act_rng_(MixSeed(config_.seed, 0x616374)) {
  if (config_.drones <= 0) throw std::invalid_argument("Trainer: drones must be > 0");
  if (config_.rounds <= 0) throw std::invalid_argument("Trainer: rounds must be > 0");
  if (config_.episodes_per_round <= 0) {
    throw std::invalid_argument("Trainer: episodes per round must be > 0");
  }
  if (config_.train_every <= 0 || config_.baseline_train_every < 0) {
    throw std::invalid_argument("Trainer: train_every must be >= 1 (got " +
                                std::to_string(config_.train_every) +
                                ") and baseline_train_every >= 0 (got " +
                                std::to_string(config_.baseline_train_every) + ")");
  }
  // Distillation labels MARL-SA's learner; the other methods fly as without it.
  if (config_.method != TrainMethod::kMarlSa) config_.distil = DistilSource::kNone;
  if (config_.distil != DistilSource::kNone) {
    if (config_.distil_every <= 0) {
      throw std::invalid_argument("Trainer: distil_every must be >= 1 (got " +
                                  std::to_string(config_.distil_every) + ")");
    }
    if (config_.distil_depth < 1 || config_.distil_depth > kMaxPlanDepth) {
      throw std::invalid_argument("Trainer: distil_depth must be in 1.." +
                                  std::to_string(kMaxPlanDepth) + " (got " +
                                  std::to_string(config_.distil_depth) + ")");
    }
    if (config_.distil_filter.min_gain >= 0.0 && config_.distil_depth != 1) {
      throw std::invalid_argument(
          "Trainer: distil_filter.min_gain compares depth-1 rollouts: needs distil_depth 1 (got " +
          std::to_string(config_.distil_depth) + ")");
    }
    if (config_.distil_filter.anchor && config_.distil_filter.min_gain < 0.0) {
      throw std::invalid_argument("Trainer: distil_filter.anchor needs a min_gain >= 0 (got " +
                                  std::to_string(config_.distil_filter.min_gain) + ")");
    }
  }
  if (config_.world.max_steps <= 0) config_.world.max_steps = DefaultMaxSteps(*paths_);
  search_ = std::make_shared<SearchPolicy>(paths_, config_.search);
  encoder_ = config_.encoder
                 ? config_.encoder
                 : std::make_shared<Encoder>(search_, config_.mask, config_.search_hint,
                                             config_.drone_blocks ? config_.drones - 1 : 0);
  if (encoder_->num_nodes() != paths_->graph().NumNodes()) {
    throw std::invalid_argument("Trainer: the encoder is for " +
                                std::to_string(encoder_->num_nodes()) + " nodes, the map has " +
                                std::to_string(paths_->graph().NumNodes()));
  }
  const int n = paths_->graph().NumNodes();
  config_.dqn.action_mask = config_.mask != ActionMask::kNone;
  if (config_.dqn.hidden.empty()) config_.dqn.hidden = {n};
  config_.dqn.skip_offset = config_.search_hint ? encoder_->layout().hint() : 0;
  if ((config_.method == TrainMethod::kIndependent || config_.method == TrainMethod::kShared) &&
      !config_.baseline_skip) {
    config_.dqn.input_skip = 0.0;  // the baselines learn from zero, with no prior
  }
  if (config_.reward_scale <= 0.0) {
    double sum = 0.0;
    int64_t pairs = 0;
    for (NodeId g = 0; g < n; ++g) {
      const std::span<const int> d = paths_->DistancesTo(g);
      for (NodeId u = 0; u < n; ++u) {
        if (u != g && d[u] < kUnreachable) sum += d[u], ++pairs;
      }
    }
    const double mean = pairs ? sum / pairs : 1.0;
    config_.reward_scale = 10.0 / (config_.drones * std::max(1.0, mean));
  }
  int networks = 0;
  switch (config_.method) {
    case TrainMethod::kMarlSa:
    case TrainMethod::kShared:
      networks = 1;
      break;
    case TrainMethod::kIndependent:
      networks = config_.drones;
      break;
    case TrainMethod::kSearch:
      networks = 0;
      break;
  }
  for (int i = 0; i < networks; ++i) {
    DqnConfig c = config_.dqn;
    c.seed = MixSeed(config_.seed, 0x6e6574 + i);
    dqns_.push_back(std::make_unique<Dqn>(encoder_->size(), n, c));
  }
  remembered_.assign(networks, 0);
}

int64_t Trainer::total_episodes() const {
  return static_cast<int64_t>(config_.rounds) * config_.episodes_per_round;
}

int Trainer::RoundOf(int64_t episode) const {
  return static_cast<int>(episode / config_.episodes_per_round) + 1;
}

double Trainer::Epsilon(int64_t episode) const {
  if (config_.method == TrainMethod::kSearch) return 0.0;
  double start = config_.method == TrainMethod::kMarlSa ? config_.eps_start_first
                                                        : config_.eps_start_baselines;
  double span = config_.eps_decay_fraction * static_cast<double>(config_.episodes_per_round);
  double t = static_cast<double>(episode % config_.episodes_per_round);
  if (config_.method == TrainMethod::kMarlSa) {
    if (RoundOf(episode) > 1) start = config_.eps_start_later;
  } else {
    // The baselines learn from zero over the whole run: one schedule over all episodes.
    span *= config_.rounds;
    t = static_cast<double>(episode);
  }
  if (span <= 0 || t >= span) return config_.eps_end;
  return start + (config_.eps_end - start) * (t / span);
}

std::string Trainer::WeightBytes(int i) const {
  return SerializeNetwork(
      dqns_[i]->net(),
      PolicyMetadataJson(*encoder_, config_.dqn.input_skip, config_.dqn.skip_offset, config_.shield,
                         config_.shield_lookahead, Plan()));
}

PlanConfig Trainer::Plan() const {
  PlanConfig p;
  p.depth = config_.plan_depth;
  p.others = config_.plan_others;
  return p;
}

void Trainer::BeginRound(int round) {
  round_started_ = round;
  if (config_.method != TrainMethod::kMarlSa) return;
  if (round == 1) {
    others_bytes_.clear();
    others_version_ = 0;
  } else {
    // The non-learning drones copy the learner's network, frozen; only the learner trains on.
    others_bytes_ = WeightBytes(0);
    others_version_ = round - 1;
    if (config_.clear_memory_each_round) {
      dqns_[0]->ClearMemory();
      // The demonstrations were against search drones: not this round's environment.
      dqns_[0]->ClearDemos();
    }
  }
  env_->SetOthersPolicy(kDqnWeightsFormat, others_bytes_, others_version_);
}

bool Trainer::Run(const std::function<void(const EpisodeRecord&)>& on_episode,
                  const std::function<void(const std::string&)>& checkpoint,
                  int64_t checkpoint_every, const std::function<bool()>& should_stop) {
  ResendOthersPolicy();
  while (episode_ < total_episodes()) {
    if (should_stop && should_stop()) {
      if (checkpoint) checkpoint(SerializeState());
      return false;
    }
    const int round = RoundOf(episode_);
    if (round != round_started_) BeginRound(round);
    TrainEpisode(on_episode);
    const bool round_end = episode_ % config_.episodes_per_round == 0;
    if (round_end && config_.method == TrainMethod::kMarlSa) {
      round_weights_.push_back(WeightBytes(0));
    }
    if (checkpoint && ((checkpoint_every > 0 && episode_ % checkpoint_every == 0) || round_end)) {
      checkpoint(SerializeState());
    }
  }
  return true;
}

std::vector<NodeId> Trainer::TeacherActions(const Task& task, int64_t episode) {
  if (config_.method != TrainMethod::kMarlSa || config_.teacher_episodes <= 0) return {};
  const int round = RoundOf(episode);
  if (round != 1 && !config_.teacher_every_round) return {};
  if (episode % config_.episodes_per_round >= config_.teacher_episodes) return {};
  if (!teacher_world_) {
    teacher_world_ = std::make_unique<World>(paths_->graph_ptr(), config_.world);
    teacher_search_ = std::make_unique<SearchPolicy>(paths_, config_.search);
  }
  teacher_world_->Reset(task);
  const BestResponseResult r = SolveTeacher();
  if (!r.solved) {
    ++teacher_stats_.unsolved;
    return {};
  }
  ++teacher_stats_.episodes;
  return r.actions;
}

Policy* Trainer::OthersPolicy(FrozenCopy* copy, Policy* search) {
  if (copy->version != others_version_) {
    copy->policy.reset();
    if (!others_bytes_.empty()) {
      copy->policy = std::make_unique<DqnPolicy>(others_bytes_, paths_, "frozen copy");
    }
    copy->version = others_version_;
  }
  return copy->policy ? copy->policy.get() : search;
}

bool Trainer::DistilEpisode(int64_t episode) const {
  if (config_.distil == DistilSource::kNone || config_.method != TrainMethod::kMarlSa) return false;
  return (episode % config_.episodes_per_round) % config_.distil_every == 0;
}

std::unique_ptr<DistilLabeller> Trainer::MakeLabeller() {
  // The others: the same bytes the environment's other drones fly (null in round 1: the search
  // module).
  return std::make_unique<DistilLabeller>(
      dqns_[0]->net(), encoder_, config_.dqn.input_skip, config_.dqn.skip_offset, config_.shield,
      config_.shield_lookahead, config_.distil_depth, config_.distil_search_base,
      OthersPolicy(&distil_others_, nullptr), *search_);
}

BestResponseResult Trainer::SolveTeacher() {
  // The same bytes the environment's other drones fly, so the teacher's run is theirs.
  Policy* fly = OthersPolicy(&teacher_others_, teacher_search_.get());
  std::vector<Policy*> others(teacher_world_->NumDrones(), fly);
  others[0] = nullptr;
  BestResponseResult r =
      SolveBestResponse(*teacher_world_, 0, others, config_.teacher_states, paths_.get());
  teacher_stats_.states_expanded += r.expanded;
  return r;
}

std::vector<double> Trainer::CounterfactualRewards(const Task& task) {
  if (!cf_world_) {
    cf_world_ = std::make_unique<World>(paths_->graph_ptr(), config_.world);
    cf_search_ = std::make_unique<SearchPolicy>(paths_, config_.search);
  }

  World& w = *cf_world_;
  w.Reset(task);
  Policy* others = OthersPolicy(&cf_others_, cf_search_.get());
  std::vector<NodeId> joint(task.NumDrones(), kNoNode);
  std::vector<double> rewards;
  while (!w.done()) {
    for (int i = 0; i < w.NumDrones(); ++i) {
      joint[i] = (i == 0 ? static_cast<Policy*>(cf_search_.get()) : others)->Act(Observe(w, i));
    }
    const StepResult r = w.Step(joint);
    rewards.push_back(config_.reward_scale *
                      (r.team_reward - config_.collision_penalty * r.collisions));
  }
  return rewards;
}

void Trainer::TrainEpisode(const std::function<void(const EpisodeRecord&)>& on_episode) {
  const Task task = GenerateTask(paths_->graph().NumNodes(), config_.drones, config_.seed,
                                 static_cast<uint64_t>(episode_));
  const EpisodeRecord rec = FlyEpisode(episode_, env_, task);
  ++episode_;
  if (on_episode) on_episode(rec);
}

void Trainer::ResendOthersPolicy() {
  if (config_.method == TrainMethod::kMarlSa && round_started_ > 0) {
    env_->SetOthersPolicy(kDqnWeightsFormat, others_bytes_, others_version_);  // after a resume
  }
}

void Trainer::EnterRound(int round) {
  if (round != round_started_) BeginRound(round);
}

void Trainer::SetEpisodesDone(int64_t episodes) {
  if (episodes < episode_ || episodes > total_episodes()) {
    throw std::invalid_argument("Trainer::SetEpisodesDone: " + std::to_string(episodes) +
                                " episodes done, outside " + std::to_string(episode_) + ".." +
                                std::to_string(total_episodes()));
  }
  while (episode_ < episodes) {
    ++episode_;
    if (episode_ % config_.episodes_per_round == 0 && config_.method == TrainMethod::kMarlSa) {
      round_weights_.push_back(WeightBytes(0));
    }
  }
}

EpisodeRecord Trainer::FlyEpisode(int64_t episode, TrainingEnvironment* env, const Task& task) {
  const int nd = config_.drones;
  // Distillation: the learner flies this episode and the rollout labels its decisions (in place
  // of the teacher, if it would have flown it).
  const bool distil = DistilEpisode(episode);
  std::unique_ptr<DistilLabeller> labeller;
  if (distil) {
    labeller = MakeLabeller();
    ++distil_stats_.episodes;
  }
  // Drone 0 flies the teacher's actions (demonstrations) in the teacher's episodes.
  std::vector<NodeId> teacher = distil ? std::vector<NodeId>() : TeacherActions(task, episode);
  bool demo = !teacher.empty();
  // DAgger: the learner flies some of the teacher's episodes, the teacher labels its decisions.
  bool dagger = false;
  if (demo && config_.dagger) {
    Rng coin(MixSeed(config_.seed, 0x646167676572ULL + static_cast<uint64_t>(episode)));
    dagger = !coin.Bernoulli(config_.dagger_beta);
    if (dagger) {
      demo = false;
      --teacher_stats_.episodes;
      ++teacher_stats_.dagger_episodes;
    }
  }
  int plan_start = 0;     // the step teacher[0] is for (the plan is solved again mid-episode)
  bool plan_ok = dagger;  // the learner has followed the teacher's plan so far
  const bool baseline =
      config_.method == TrainMethod::kIndependent || config_.method == TrainMethod::kShared;
  std::vector<bool> controlled(nd, false);
  if (config_.method == TrainMethod::kMarlSa) controlled[0] = true;
  if (baseline) controlled.assign(nd, true);
  env->Reset(task, controlled);
  const double eps = Epsilon(episode);
  const double gamma = config_.dqn.gamma;
  // Difference rewards: the learning reward of each step of the counterfactual episode.
  const bool difference = config_.difference_reward && config_.method == TrainMethod::kMarlSa;
  const std::vector<double> counterfactual =
      difference ? CounterfactualRewards(task) : std::vector<double>();

  struct Pending {
    bool open = false;
    Transition t;
    double reward = 0.0;
    double discount = 1.0;  // product of per-step discounts so far (per-step mode)
  };
  std::vector<Pending> pend(nd);
  const int train_every = baseline && config_.baseline_train_every > 0
                              ? config_.baseline_train_every
                              : config_.train_every;
  // Which network drone i flies and trains: its own (independent) or the one shared.
  auto net_of = [&](int i) { return config_.method == TrainMethod::kIndependent ? i : 0; };
  auto dqn_of = [&](int i) -> Dqn& { return *dqns_[net_of(i)]; };
  double loss_sum = 0.0;
  int loss_n = 0;
  // Hands a finished transition to drone i's network and runs the updates that are due.
  auto emit = [&](int i, const Transition& t) {
    Dqn& dqn = dqn_of(i);
    if (i == 0 && (demo || dagger) && !t.valid.empty()) {  // a demonstration or a DAgger label
      dqn.RememberDemo(t);
      ++teacher_stats_.demonstrations;
    } else if (i == 0 && distil && !t.valid.empty()) {  // the rollout's label
      dqn.RememberDemo(t);
    } else {
      dqn.Remember(t);
    }
    const int64_t seen = ++remembered_[net_of(i)];
    const int updates = seen % train_every == 0 ? config_.updates_per_transition : 0;
    for (int u = 0; u < updates; ++u) {
      const double loss = dqn.Update();
      if (loss >= 0) loss_sum += loss, ++loss_n;
    }
  };
  // n-step returns: the last n one-decision transitions of each drone; the oldest is emitted
  // with the discounted sum of their rewards and the state n decisions later.
  const int n_step = std::max(1, config_.n_step);
  std::vector<std::vector<Transition>> chain(n_step > 1 ? nd : 0);
  auto emit_oldest = [&](int i) {
    std::vector<Transition>& c = chain[i];
    Transition t = c.front();
    double reward = 0.0, discount = 1.0;
    for (const Transition& m : c) {
      reward += discount * m.reward;
      discount *= m.discount;
      t.next = m.next;
      t.next_valid = m.next_valid;
      if (m.discount == 0.0f) break;  // terminal: nothing after it counts
    }
    t.reward = static_cast<float>(reward);
    t.discount = static_cast<float>(discount);
    emit(i, t);
    c.erase(c.begin());
  };
  auto close = [&](int i, const SparseVector* next, const std::vector<int>* next_valid,
                   bool terminal) {
    Pending& p = pend[i];
    p.t.reward = static_cast<float>(p.reward);
    p.t.discount =
        terminal ? 0.0f : static_cast<float>(config_.discount_per_step ? p.discount : gamma);
    if (next) {
      p.t.next = *next;
      p.t.next_valid = *next_valid;
    } else {
      p.t.next.Clear();
      p.t.next_valid.clear();
    }
    p.open = false;
    if (n_step == 1) {
      emit(i, p.t);
      return;
    }
    chain[i].push_back(p.t);
    if (static_cast<int>(chain[i].size()) == n_step) emit_oldest(i);
  };

  std::vector<NodeId> actions(nd, kNoNode);
  SparseVector tau;
  std::vector<int> valid;
  StepResult last;
  int collisions = 0;
  while (!env->done()) {
    const std::span<const DroneState> drones = env->drones();
    for (int i = 0; i < nd; ++i) {
      if (!controlled[i]) continue;
      const DroneState& d = drones[i];
      if (!d.Active() || d.pos.OnEdge()) {
        actions[i] = IdleAction(d);  // nothing to decide
        continue;
      }
      const Observation obs{i, env->step(), drones};
      encoder_->Encode(obs, &tau, &valid);
      if (pend[i].open) close(i, &tau, &valid, false);
      Pending& p = pend[i];
      p.t.expert = -1;
      int a;
      if (dagger && i == 0) {
        if (!plan_ok) {
          // The learner left the plan (or the last solve failed): the teacher solves again
          // from where the learner is.
          teacher_world_->Reset(std::vector<DroneState>(drones.begin(), drones.end()), env->step());
          const BestResponseResult r = SolveTeacher();
          ++teacher_stats_.resolves;
          plan_ok = r.solved;
          if (r.solved) {
            teacher = r.actions;
            plan_start = env->step();
          } else {
            ++teacher_stats_.resolves_unsolved;
          }
        }
        a = dqn_of(i).Act(tau, valid, eps, act_rng_);
        p.t.valid.clear();
        if (plan_ok) {
          const size_t t = static_cast<size_t>(env->step() - plan_start);
          const NodeId expert = t < teacher.size() ? teacher[t] : d.pos.node;
          p.t.valid = valid;
          if (std::find(valid.begin(), valid.end(), expert) == valid.end()) {
            p.t.valid.push_back(expert);
            ++teacher_stats_.outside_mask;
          }
          ++teacher_stats_.labels;
          if (expert != a) {
            p.t.expert = expert;
            ++teacher_stats_.disagreements;
            plan_ok = false;
          }
        }
      } else if (distil && i == 0) {
        a = dqn_of(i).Act(tau, valid, eps, act_rng_);
        NodeId label = labeller->Label(obs);
        bool keep = true;
        const DistilFilter& filter = config_.distil_filter;
        if (filter.greedy_only && a != dqn_of(i).Greedy(tau, valid)) {
          keep = false;  // the learner explored here
        } else if (filter.min_gain >= 0.0 && labeller->Gain(obs, label) <= filter.min_gain) {
          keep = filter.anchor;
          const NodeId base = labeller->Base(obs);
          if (keep && label != base) label = base, ++distil_stats_.anchored;
        }
        p.t.valid.clear();
        if (!keep) ++distil_stats_.unlabelled;
        if (keep) {
          p.t.valid = valid;
          if (std::find(valid.begin(), valid.end(), label) == valid.end()) {
            p.t.valid.push_back(label);  // the margin still ranks it first among the allowed ones
            ++distil_stats_.outside_mask;
          }
          ++distil_stats_.labels;
          if (label != a) {
            p.t.expert = label;
            ++distil_stats_.disagreements;
          }
        }
      } else if (demo && i == 0) {
        const size_t t = static_cast<size_t>(env->step());
        a = t < teacher.size() ? teacher[t] : d.pos.node;
        p.t.valid = valid;
        if (config_.dqn.action_mask && std::find(valid.begin(), valid.end(), a) == valid.end()) {
          p.t.valid.push_back(a);  // the margin still ranks it first among the allowed ones
          ++teacher_stats_.outside_mask;
        }
        if (config_.search_hint && SkipInput(tau, encoder_->layout().hint(), a) == 0) {
          ++teacher_stats_.deviations;
        }
      } else {
        a = dqn_of(i).Act(tau, valid, eps, act_rng_);
        p.t.valid.clear();
      }
      p.open = true;
      p.t.state = tau;
      p.t.action = a;
      p.reward = 0.0;
      p.discount = 1.0;
      actions[i] = a;
    }
    const size_t step_index = static_cast<size_t>(env->step());
    last = env->Step(actions);
    collisions += last.collisions;
    double r =
        config_.reward_scale * (last.team_reward - config_.collision_penalty * last.collisions);
    if (difference && step_index < counterfactual.size()) r -= counterfactual[step_index];
    for (auto& p : pend) {
      if (!p.open) continue;
      p.reward += config_.discount_per_step ? p.discount * r : r;
      p.discount *= gamma;
    }
  }
  // Difference rewards: the counterfactual's steps after this episode ended (it flew longer) are
  // credited to the transitions still open, as if their rewards had continued.
  for (size_t k = static_cast<size_t>(env->step()); difference && k < counterfactual.size(); ++k) {
    for (auto& p : pend) {
      if (!p.open) continue;
      p.reward -= config_.discount_per_step ? p.discount * counterfactual[k] : counterfactual[k];
      p.discount *= gamma;
    }
  }
  // Close what is still open: terminal unless the episode was cut by the step limit.
  const std::span<const DroneState> drones = env->drones();
  for (int i = 0; i < nd; ++i) {
    if (!pend[i].open) continue;
    if (last.truncated && drones[i].Active()) {
      const Observation obs{i, env->step(), drones};
      encoder_->Encode(obs, &tau, &valid);
      close(i, &tau, &valid, false);
    } else {
      close(i, nullptr, nullptr, true);
    }
  }
  for (int i = 0; i < static_cast<int>(chain.size()); ++i) {
    while (!chain[i].empty()) emit_oldest(i);
  }

  EpisodeRecord rec;
  rec.episode = episode;
  rec.round = RoundOf(episode);
  rec.drones = nd;
  for (const DroneState& d : drones) {
    if (d.status == DroneStatus::kArrived) ++rec.arrived;
    rec.team_cost += d.cost;
  }
  rec.collision = collisions > 0;
  rec.truncated = last.truncated;
  rec.steps = env->step();
  rec.epsilon = eps;
  rec.loss = loss_n ? loss_sum / loss_n : 0.0;
  return rec;
}

std::vector<std::unique_ptr<Policy>> Trainer::EvaluationPolicies(int drones) const {
  std::vector<std::unique_ptr<Policy>> out;
  for (int i = 0; i < drones; ++i) {
    if (dqns_.empty()) {
      out.push_back(std::make_unique<SearchPolicy>(paths_, config_.search));
    } else {
      const Dqn& d = *dqns_[i % dqns_.size()];
      out.push_back(std::make_unique<DqnPolicy>(d.net(), encoder_, config_.dqn.input_skip,
                                                config_.dqn.skip_offset, config_.shield,
                                                config_.shield_lookahead, Plan()));
    }
  }
  return out;
}

std::string Trainer::ConfigFingerprint() const {
  std::ostringstream s;
  s << ToString(config_.method) << " drones=" << config_.drones << " rounds=" << config_.rounds
    << " E=" << config_.episodes_per_round << " seed=" << config_.seed
    << " nodes=" << paths_->graph().NumNodes() << " mask=" << ToString(config_.mask)
    << " scale=" << config_.reward_scale << " input=" << encoder_->size()
    << " skip=" << config_.dqn.input_skip << " shield=" << config_.shield
    << " train_every=" << config_.train_every << "/" << config_.baseline_train_every << " hidden=";
  for (int h : config_.dqn.hidden) s << h << ';';
  if (config_.n_step > 1) s << " n_step=" << config_.n_step;
  if (config_.drone_blocks) s << " drone_blocks";
  if (config_.difference_reward) s << " difference_reward";
  if (config_.shield_lookahead > 0) s << " shield_lookahead=" << config_.shield_lookahead;
  if (config_.plan_depth > 0) {
    s << " plan_depth=" << config_.plan_depth << "/" << ToString(config_.plan_others);
  }
  if (config_.dqn.prioritized) {
    s << " prioritized=" << config_.dqn.priority_alpha << "/" << config_.dqn.priority_beta << "/"
      << config_.dqn.priority_beta_updates << "/" << config_.dqn.priority_eps;
  }
  if (config_.distil != DistilSource::kNone) {
    s << " distil=" << ToString(config_.distil) << "/" << config_.distil_every << "/"
      << config_.distil_depth << " margin=" << config_.dqn.margin << "/" << config_.dqn.demo_weight
      << "/" << config_.dqn.demo_fraction << "/" << config_.dqn.demo_capacity;
    const DistilFilter& f = config_.distil_filter;
    if (f.active()) {
      s << " distil_filter=" << f.min_gain << "/" << f.anchor << "/" << f.greedy_only;
    }
    if (config_.distil_search_base) s << " distil_search_base";
  }
  if (config_.teacher_episodes > 0) {
    s << " teacher=" << config_.teacher_episodes << "/" << config_.teacher_states
      << (config_.teacher_every_round ? "/every-round" : "")
      << (config_.dagger ? "/dagger=" + std::to_string(config_.dagger_beta) : "")
      << " margin=" << config_.dqn.margin << "/" << config_.dqn.demo_weight << "/"
      << config_.dqn.demo_fraction;
  }
  return s.str();
}

namespace {
constexpr uint32_t kTrainerMagic = 0x4c4b5953;  // "SYKL"
// Version 3 ends with an FNV-1a 64 checksum of every byte before it (version 2 had none); version
// 4 adds the finished rounds' weights and the teacher's counts (so that a resumed run reports
// the whole run). Version 3 is still read.
constexpr uint32_t kTrainerVersion = 4;
constexpr uint32_t kTrainerVersionWithoutHistory = 3;
constexpr size_t kChecksumBytes = sizeof(uint64_t);

// The teacher's counts in checkpoint order.
template <typename F>
void ForEachTeacherCount(TeacherStats& s, F&& f) {
  for (int64_t* v : {&s.episodes, &s.unsolved, &s.demonstrations, &s.deviations, &s.outside_mask,
                     &s.states_expanded, &s.dagger_episodes, &s.labels, &s.disagreements,
                     &s.resolves, &s.resolves_unsolved}) {
    f(*v);
  }
}

// The distillation's counts in checkpoint order (written only when distillation is on, so every
// other checkpoint keeps its bytes; the configuration's fingerprint says which).
template <typename F>
void ForEachDistilCount(DistilStats& s, F&& f) {
  for (int64_t* v : {&s.episodes, &s.labels, &s.disagreements, &s.outside_mask}) f(*v);
}

// With a DistilFilter, its counts after those (in checkpoint order).
template <typename F>
void ForEachDistilFilterCount(DistilStats& s, F&& f) {
  for (int64_t* v : {&s.unlabelled, &s.anchored}) f(*v);
}
}  // namespace

std::string Trainer::SerializeState() const {
  ByteWriter w;
  w.Put(kTrainerMagic);
  w.Put(kTrainerVersion);
  w.PutBytes(ConfigFingerprint());
  w.Put<int64_t>(episode_);
  w.Put<int32_t>(round_started_);
  w.Put<int32_t>(others_version_);
  w.PutBytes(others_bytes_);
  w.Put(act_rng_);
  w.Put<uint32_t>(dqns_.size());
  for (const auto& d : dqns_) w.PutBytes(d->SerializeState());
  for (int64_t n : remembered_) w.Put<int64_t>(n);
  w.Put<uint32_t>(round_weights_.size());
  for (const std::string& b : round_weights_) w.PutBytes(b);
  TeacherStats stats = teacher_stats_;
  ForEachTeacherCount(stats, [&](int64_t& v) { w.Put<int64_t>(v); });
  if (config_.distil != DistilSource::kNone) {
    DistilStats distil = distil_stats_;
    ForEachDistilCount(distil, [&](int64_t& v) { w.Put<int64_t>(v); });
    if (config_.distil_filter.active()) {
      ForEachDistilFilterCount(distil, [&](int64_t& v) { w.Put<int64_t>(v); });
    }
  }
  const uint64_t sum = Fnv1a(w.str().data(), w.str().size());
  w.Put<uint64_t>(sum);
  return w.str();
}

void Trainer::RestoreState(const std::string& bytes, const std::string& what) {
  uint32_t version = 0;
  {
    // Magic, version and checksum are checked before any field is used: one flipped bit is
    // refused here instead of reaching the networks.
    ByteReader head(bytes, what);
    if (head.Get<uint32_t>() != kTrainerMagic) head.Fail("not a skylane-learner checkpoint");
    version = head.Get<uint32_t>();
    if (version != kTrainerVersion && version != kTrainerVersionWithoutHistory) {
      head.Fail(
          "unsupported checkpoint version " + std::to_string(version) +
          " (this build reads versions " + std::to_string(kTrainerVersionWithoutHistory) + " and " +
          std::to_string(kTrainerVersion) +
          (version == 2 ? "; version 2 has no checksum: train again without --resume)" : ")"));
    }
    if (bytes.size() < 2 * sizeof(uint32_t) + kChecksumBytes) head.Fail("truncated checkpoint");
    uint64_t stored = 0;
    std::memcpy(&stored, bytes.data() + bytes.size() - kChecksumBytes, kChecksumBytes);
    if (stored != Fnv1a(bytes.data(), bytes.size() - kChecksumBytes)) {
      throw std::runtime_error(what +
                               ": checksum mismatch: the checkpoint is corrupted (a changed, "
                               "missing or extra byte) and was not used; train again without "
                               "--resume");
    }
  }
  const std::string body = bytes.substr(0, bytes.size() - kChecksumBytes);
  ByteReader r(body, what);
  r.Get<uint32_t>();  // magic and version, checked above
  r.Get<uint32_t>();
  const std::string fp = r.GetBytes();
  if (fp != ConfigFingerprint()) {
    r.Fail("checkpoint was written by a different configuration: '" + fp + "' vs '" +
           ConfigFingerprint() + "'");
  }
  episode_ = r.Get<int64_t>();
  if (episode_ < 0 || episode_ > total_episodes()) {
    r.Fail("episode " + std::to_string(episode_) + " outside 0.." +
           std::to_string(total_episodes()));
  }
  round_started_ = r.Get<int32_t>();
  if (round_started_ < 0 || round_started_ > config_.rounds) {
    r.Fail("round " + std::to_string(round_started_) + " outside 0.." +
           std::to_string(config_.rounds));
  }
  others_version_ = r.Get<int32_t>();
  others_bytes_ = r.GetBytes();
  act_rng_ = r.Get<Rng>();
  if (r.Get<uint32_t>() != dqns_.size()) r.Fail("network count mismatch");
  for (auto& d : dqns_) d->RestoreState(r.GetBytes());
  for (int64_t& n : remembered_) n = r.Get<int64_t>();
  round_weights_.clear();
  teacher_stats_ = TeacherStats{};
  distil_stats_ = DistilStats{};
  restored_without_history_ = version == kTrainerVersionWithoutHistory;
  const int64_t finished_rounds = episode_ / config_.episodes_per_round;
  const int64_t expected = config_.method == TrainMethod::kMarlSa ? finished_rounds : 0;
  if (restored_without_history_) {
    round_weights_.assign(expected, std::string());  // unknown: kept in place for the numbering
  } else {
    const uint32_t n = r.Get<uint32_t>();
    if (n != expected) {
      r.Fail(std::to_string(n) + " round weights for " + std::to_string(expected) +
             " finished round(s)");
    }
    for (uint32_t k = 0; k < n; ++k) round_weights_.push_back(r.GetBytes());
    ForEachTeacherCount(teacher_stats_, [&](int64_t& v) {
      v = r.Get<int64_t>();
      if (v < 0) r.Fail("negative teacher count " + std::to_string(v));
    });
    if (config_.distil != DistilSource::kNone) {
      ForEachDistilCount(distil_stats_, [&](int64_t& v) {
        v = r.Get<int64_t>();
        if (v < 0) r.Fail("negative distillation count " + std::to_string(v));
      });
      if (config_.distil_filter.active()) {
        ForEachDistilFilterCount(distil_stats_, [&](int64_t& v) {
          v = r.Get<int64_t>();
          if (v < 0) r.Fail("negative distillation count " + std::to_string(v));
        });
      }
    }
  }
  if (!r.AtEnd()) r.Fail("trailing bytes");
}

}  // namespace skylane
