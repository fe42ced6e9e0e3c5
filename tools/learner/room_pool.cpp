#include "room_pool.h"

#include <spdlog/spdlog.h>

#include <stdexcept>
#include <thread>
#include <utility>

#include "common/core/rng.h"
#include "common/core/task.h"

namespace skylane::learner {

uint64_t RoomSeed(uint64_t run_seed, int k) {
  return k == 0 ? run_seed : MixSeed(run_seed, 0x726f6f6dULL + static_cast<uint64_t>(k));
}

namespace {

// How long a room whose episode has started waits at a round's barrier before it flies that
// episode out untrained: well under the server's eviction (evict_after_timeouts x
// step_timeout_ms, 5 x 2 s by default).
constexpr std::chrono::milliseconds kBarrierPatience{1000};

std::pair<std::string, uint16_t> SplitServer(const std::string& server) {
  const auto colon = server.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == server.size()) {
    throw std::invalid_argument("--server must be HOST:PORT (got '" + server + "')");
  }
  const int port = std::stoi(server.substr(colon + 1));
  if (port <= 0 || port > 65535) {
    throw std::invalid_argument("--server " + server + ": port out of range");
  }
  return {server.substr(0, colon), static_cast<uint16_t>(port)};
}

}  // namespace

void RoomPool::Broadcast::Reset(const Task&, const std::vector<bool>&) {
  throw std::logic_error("RoomPool's broadcast environment flies no episode (Reset)");
}

StepResult RoomPool::Broadcast::Step(const std::vector<NodeId>&) {
  throw std::logic_error("RoomPool's broadcast environment flies no episode (Step)");
}

void RoomPool::Broadcast::SetOthersPolicy(const std::string& format, const std::string& bytes,
                                          int version) {
  pool_->policy_format_ = format;
  pool_->policy_bytes_ = bytes;
  pool_->policy_version_ = version;
  ++pool_->policy_generation_;
}

RoomPool::RoomPool(RoomPoolOptions options) : options_(std::move(options)) {
  if (options_.servers.empty()) throw std::invalid_argument("RoomPool: no --server given");
  if (options_.rooms <= 0) {
    throw std::invalid_argument("--rooms must be >= 1 (got " + std::to_string(options_.rooms) +
                                ")");
  }
}

RoomPool::~RoomPool() {
  finished_ = true;
  cv_.notify_all();
}

int RoomPool::alive() const {
  int n = 0;
  for (const Room& r : rooms_) n += r.open;
  return n;
}

void RoomPool::Open() {
  rooms_.resize(options_.rooms);
  reports_.resize(options_.rooms);
  bool have_config = false;
  for (int k = 0; k < options_.rooms; ++k) {
    Room& room = rooms_[k];
    RoomReport& rep = reports_[k];
    rep.index = k;
    rep.name = options_.prefix + "-" + std::to_string(k);
    rep.server = options_.servers[k % options_.servers.size()];
    try {
      const auto [host, port] = SplitServer(rep.server);
      client::ClientOptions co;
      co.name = "skylane-learner";
      co.role = wire::ROLE_LEARNER;
      co.should_stop = [this] { return finished_.load(); };
      room.client = std::make_unique<client::Client>(co);
      room.client->Connect(host, port);
      client::RoomHandle handle;
      try {
        handle = room.client->Join(rep.name);
      } catch (const client::ClientError& e) {
        if (e.kind() != client::ErrorKind::kServer || e.code() != wire::UNKNOWN_ROOM) throw;
        wire::RoomConfig rc;
        rc.set_name(rep.name);
        rc.set_map(options_.map);
        rc.set_num_drones(options_.drones);
        rc.set_seed(RoomSeed(options_.seed, k));
        rc.set_vanish_at_goal(options_.vanish_at_goal);
        rc.set_max_steps(options_.max_steps);
        handle = room.client->Create(rc);
        rep.created = true;
      }
      const wire::RoomConfig& rc = handle.info.config();
      rep.seed = rc.seed();
      if (!have_config) {
        config_ = rc;
        graph_ = handle.graph;
        have_config = true;
      } else if (rc.map() != config_.map() || rc.num_drones() != config_.num_drones() ||
                 rc.vanish_at_goal() != config_.vanish_at_goal() ||
                 rc.max_steps() != config_.max_steps()) {
        throw std::runtime_error("room " + rep.name + " on " + rep.server + " is " + rc.map() +
                                 " with " + std::to_string(rc.num_drones()) +
                                 " drones (vanish_at_goal " + std::to_string(rc.vanish_at_goal()) +
                                 ", max_steps " + std::to_string(rc.max_steps()) +
                                 "), the first room " + config_.name() + " " + config_.map() +
                                 " with " + std::to_string(config_.num_drones()) +
                                 " drones: every room of one learner must be alike");
      }
      room.client->ClaimIds({0});
      room.env = std::make_unique<RoomEnvironment>(room.client.get(), handle.graph->NumNodes(),
                                                   rc.num_drones(), options_.step_timeout,
                                                   options_.search_rule);
      room.open = true;
      spdlog::info("room {} on {}: {} ({} drones, seed {}), {}; flying drone 0", rep.name,
                   rep.server, rc.map(), rc.num_drones(), rc.seed(),
                   rep.created ? "created" : "joined");
    } catch (const std::exception& e) {
      if (std::string(e.what()).find("must be alike") != std::string::npos) throw;
      rep.dropped = std::string("cannot open: ") + e.what();
      spdlog::warn("room {} on {} dropped: {}", rep.name, rep.server, rep.dropped);
      room.client.reset();
    }
  }
  for (int a = 0; a < options_.rooms; ++a) {
    for (int b = a + 1; b < options_.rooms; ++b) {
      if (rooms_[a].open && rooms_[b].open && reports_[a].seed == reports_[b].seed) {
        spdlog::warn("rooms {} and {} have the same seed {}: they fly the same tasks",
                     reports_[a].name, reports_[b].name, reports_[a].seed);
      }
    }
  }
  if (alive() == 0) throw std::runtime_error("no room could be opened (see the messages above)");
}

int64_t RoomPool::Claimable() const {
  const int64_t i = returned_.empty() ? next_ : *returned_.begin();
  if (i >= total_) return -1;
  if (i / trainer_->config().episodes_per_round + 1 != round_) return -1;  // the round's barrier
  return i;
}

void RoomPool::Drop(int k, const std::string& why, int64_t lost_episode) {
  Room& room = rooms_[k];
  RoomReport& rep = reports_[k];
  if (!room.open) return;
  room.open = false;
  rep.dropped = why;
  rep.lost_episode = lost_episode;
  for (const auto& r : room.env->reports()) {
    ++rep.policy_reports;
    rep.policy_accepted += r.accepted();
  }
  spdlog::warn("room {} on {} dropped after {} episode(s){}: {}; {} room(s) fly on", rep.name,
               rep.server, rep.episodes,
               lost_episode >= 0 ? " (episode " + std::to_string(lost_episode) + " is flown again)"
                                 : std::string(),
               why, alive());
  room.client->Close();
}

void RoomPool::SendPolicyIfNew(int k) {
  Room& room = rooms_[k];
  if (room.policy_sent == policy_generation_) return;
  room.env->SetOthersPolicy(policy_format_, policy_bytes_, policy_version_);
  room.policy_sent = policy_generation_;
}

void RoomPool::Advance() {
  const int64_t per_round = trainer_->config().episodes_per_round;
  while (done_ < total_ && ended_[done_]) {
    ++done_;
    if (done_ % per_round == 0) {
      trainer_->SetEpisodesDone(done_);
      if (*on_round_end_) (*on_round_end_)(static_cast<int>(done_ / per_round));
      if (done_ < total_ && !stopping_) {
        round_ = static_cast<int>(done_ / per_round) + 1;
        trainer_->EnterRound(round_);
      }
    }
  }
  trainer_->SetEpisodesDone(done_);
}

void RoomPool::Fly(int k) {
  Room& room = rooms_[k];
  RoomReport& rep = reports_[k];
  std::unique_lock<std::mutex> lock(mu_);
  room.env->set_lock(&lock);
  std::vector<bool> controlled(config_.num_drones(), false);
  controlled[0] = true;
  while (!finished_ && !stopping_ && !AllDone() && error_.empty()) {
    Task task;
    try {
      SendPolicyIfNew(k);  // before the wait, as the single-room learner sends it
      lock.unlock();
      task = room.env->Prepare(rep.seed, controlled);
      lock.lock();
    } catch (const std::exception& e) {
      if (!lock.owns_lock()) lock.lock();
      if (!finished_) Drop(k, e.what(), -1);
      break;
    }
    rep.started = true;
    int64_t index = -1;
    const bool woken = cv_.wait_for(lock, kBarrierPatience, [&] {
      if (finished_ || stopping_ || AllDone() || !error_.empty()) return true;
      index = Claimable();
      return index >= 0;
    });
    if (!woken) {
      // The round's barrier holds (a slow room's episode is in flight): the room's episode has
      // started and the server waits for drone 0. Fly it out untrained rather than be evicted
      // (the server's evict_after_timeouts), and take the next one.
      try {
        lock.unlock();
        room.env->Skip();
        lock.lock();
      } catch (const std::exception& e) {
        if (!lock.owns_lock()) lock.lock();
        if (!finished_) Drop(k, e.what(), -1);
        break;
      }
      ++rep.skipped;
      continue;
    }
    if (index < 0 || finished_ || stopping_ || !error_.empty()) break;
    if (!returned_.empty() && *returned_.begin() == index) {
      returned_.erase(returned_.begin());
    } else {
      ++next_;
    }
    ++in_flight_;
    EpisodeRecord rec;
    try {
      SendPolicyIfNew(k);  // a round that began while this room waited for its episode
      rec = trainer_->FlyEpisode(index, room.env.get(), task);
    } catch (const std::exception& e) {
      // The lock is held again (RoomEnvironment takes it back before it throws).
      --in_flight_;
      returned_.insert(index);
      if (!finished_) Drop(k, e.what(), index);  // (finished: the run ended or failed meanwhile)
      cv_.notify_all();
      break;
    }
    --in_flight_;
    ++rep.episodes;
    ended_[index] = true;
    try {
      if (*on_episode_) (*on_episode_)(rec, rep, room.env->episode());
      Advance();
    } catch (const std::exception& e) {
      error_ = e.what();
    }
    cv_.notify_all();
  }
  room.env->set_lock(nullptr);
  cv_.notify_all();
}

bool RoomPool::Train(
    Trainer* trainer,
    const std::function<void(const EpisodeRecord&, const RoomReport&, uint64_t)>& on_episode,
    const std::function<void(int)>& on_round_end, const std::function<bool()>& stop) {
  std::unique_lock<std::mutex> lock(mu_);
  trainer_ = trainer;
  on_episode_ = &on_episode;
  on_round_end_ = &on_round_end;

  total_ = trainer->total_episodes();
  done_ = next_ = trainer->episode();
  ended_.assign(total_, false);
  for (int64_t i = 0; i < done_; ++i) ended_[i] = true;
  trainer->ResendOthersPolicy();
  if (!AllDone()) {
    round_ = static_cast<int>(done_ / trainer->config().episodes_per_round) + 1;
    trainer->EnterRound(round_);
  }
  std::vector<std::thread> threads;
  for (int k = 0; k < static_cast<int>(rooms_.size()); ++k) {
    if (rooms_[k].open) threads.emplace_back([this, k] { Fly(k); });
  }
  while (true) {
    if (AllDone() || !error_.empty() || alive() == 0) break;
    if (!stopping_ && stop && stop()) {
      stopping_ = true;
      spdlog::info("stopping: the {} episode(s) in flight end first", in_flight_);
      cv_.notify_all();
    }
    if (stopping_ && in_flight_ == 0) break;
    cv_.wait_for(lock, std::chrono::milliseconds(100));
  }
  finished_ = true;
  cv_.notify_all();
  lock.unlock();
  for (std::thread& t : threads) t.join();
  lock.lock();
  for (int k = 0; k < static_cast<int>(rooms_.size()); ++k) {
    if (!rooms_[k].open) continue;
    for (const auto& r : rooms_[k].env->reports()) {
      ++reports_[k].policy_reports;
      reports_[k].policy_accepted += r.accepted();
    }
  }
  if (!error_.empty()) throw std::runtime_error(error_);
  if (!AllDone() && !stopping_) {
    throw std::runtime_error("every room was dropped after " + std::to_string(done_) + " of " +
                             std::to_string(total_) + " episodes (see the messages above)");
  }
  return AllDone();
}

void RoomPool::Close(const std::string& reason) {
  for (Room& room : rooms_) {
    if (!room.open || !room.client) continue;
    try {
      room.client->Goodbye(reason);
    } catch (const std::exception& e) {
      spdlog::debug("goodbye: {}", e.what());
    }
  }
}

}  // namespace skylane::learner
