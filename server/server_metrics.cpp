#include "server/server_metrics.h"

#include <algorithm>
#include <cstdio>

#include "server/http_server.h"
#include "server/room.h"
#include "server/server.h"
#include "skylane.pb.h"

namespace skylane::server {
namespace {

// A label value of the text format: backslash, double quote and newline escaped.
std::string LabelValue(const std::string& v) {
  std::string out;
  out.reserve(v.size());
  for (char c : v) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out.push_back(c);
    }
  }
  return out;
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

void Head(std::string& out, const char* name, const char* type, const char* help) {
  out += "# HELP ";
  out += name;
  out += ' ';
  out += help;
  out += "\n# TYPE ";
  out += name;
  out += ' ';
  out += type;
  out += '\n';
}

void Sample(std::string& out, const char* name, uint64_t value) {
  out += name;
  out += ' ';
  out += std::to_string(value);
  out += '\n';
}

void Metric(std::string& out, const char* name, const char* type, const char* help,
            uint64_t value) {
  Head(out, name, type, help);
  Sample(out, name, value);
}

}  // namespace

uint64_t ServerMetrics::steps(const Room& room) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = rooms_.find(&room);
  return it == rooms_.end() ? 0 : it->second.steps;
}

void ServerMetrics::OnRoomEpisodeStart(const Room& room, uint64_t, const Task&) {
  std::lock_guard<std::mutex> lock(mutex_);
  rooms_[&room].last = Clock::now();
}

void ServerMetrics::OnRoomStep(const Room& room, const std::vector<NodeId>&, const StepResult&) {
  const auto now = Clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  RoomCounts& r = rooms_[&room];
  const double seconds = std::chrono::duration<double>(now - r.last).count();
  r.last = now;
  ++r.steps;
  const auto bucket =
      std::lower_bound(kStepBuckets.begin(), kStepBuckets.end(), seconds) - kStepBuckets.begin();
  ++step_buckets_[static_cast<std::size_t>(bucket)];
  step_seconds_sum_ += seconds;
  ++step_count_;
}

void ServerMetrics::OnRoomEpisodeEnd(const Room& room, uint64_t, bool aborted) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++rooms_[&room].episodes;
  if (aborted) ++episodes_aborted_;
}

void ServerMetrics::OnRoomClosed(const Room&, const std::string&) {}

std::string ServerMetrics::Text(const Server& server) const {
  std::string out;
  out.reserve(8192);
  Head(out, "skylane_build_info", "gauge", "The server's version (always 1).");
  out += "skylane_build_info{version=\"" SKYLANE_VERSION "\"} 1\n";
  Metric(out, "skylane_ready", "gauge",
         "1 when /readyz answers 200: maps loaded, accepting, not draining.",
         server.ready() ? 1 : 0);
  Metric(out, "skylane_draining", "gauge", "1 while the server drains (after SIGTERM).",
         server.draining() ? 1 : 0);
  const auto rooms = server.Rooms();
  uint64_t open = 0, running = 0;
  for (const Room* r : rooms) {
    open += !r->closed();
    running += r->running();
  }
  Metric(out, "skylane_rooms", "gauge", "Rooms open (not closed).", open);
  Metric(out, "skylane_rooms_running", "gauge", "Rooms with an episode running.", running);
  Metric(out, "skylane_sessions", "gauge", "Client connections open on the protocol port.",
         server.NumSessions());
  Metric(out, "skylane_connections_accepted_total", "counter",
         "Client connections accepted on the protocol port.", wire_.connections_accepted);

  std::unique_lock<std::mutex> lock(mutex_);  // the rooms' counts, until the wire counters
  Head(out, "skylane_room_steps_total", "counter", "Lockstep steps a room took.");
  for (const Room* r : rooms) {
    const auto it = rooms_.find(r);
    out += "skylane_room_steps_total{room=\"" + LabelValue(r->name()) + "\"} " +
           std::to_string(it == rooms_.end() ? 0 : it->second.steps) + "\n";
  }
  Head(out, "skylane_room_episodes_total", "counter",
       "Episodes a room ended (finished or aborted).");
  for (const Room* r : rooms) {
    const auto it = rooms_.find(r);
    out += "skylane_room_episodes_total{room=\"" + LabelValue(r->name()) + "\"} " +
           std::to_string(it == rooms_.end() ? 0 : it->second.episodes) + "\n";
  }
  Metric(out, "skylane_episodes_aborted_total", "counter",
         "Episodes ended before the world was done (controllers left, a room closed).",
         episodes_aborted_);

  Head(out, "skylane_step_duration_seconds", "histogram",
       "Time of one lockstep step: from its observations (the episode start or the previous "
       "step) to its result.");
  uint64_t cumulative = 0;
  for (std::size_t i = 0; i < kStepBuckets.size(); ++i) {
    cumulative += step_buckets_[i];
    out += "skylane_step_duration_seconds_bucket{le=\"" + Number(kStepBuckets[i]) + "\"} " +
           std::to_string(cumulative) + "\n";
  }
  out += "skylane_step_duration_seconds_bucket{le=\"+Inf\"} " + std::to_string(step_count_) + "\n";
  out += "skylane_step_duration_seconds_sum " + Number(step_seconds_sum_) + "\n";
  out += "skylane_step_duration_seconds_count " + std::to_string(step_count_) + "\n";
  const uint64_t map_load_failures = map_load_failures_;
  lock.unlock();

  Metric(out, "skylane_frames_received_total", "counter", "Frames received from clients.",
         wire_.frames_received);
  Metric(out, "skylane_frames_sent_total", "counter", "Frames written to clients.",
         wire_.frames_sent);
  Metric(out, "skylane_received_bytes_total", "counter", "Bytes received from clients.",
         wire_.bytes_received);
  Metric(out, "skylane_sent_bytes_total", "counter", "Bytes written to clients.", wire_.bytes_sent);
  Head(out, "skylane_errors_total", "counter", "Error messages sent to clients, by wire code.");
  const auto* codes = wire::ErrorCode_descriptor();
  for (int i = 0; i < codes->value_count(); ++i) {
    const int code = codes->value(i)->number();
    if (code <= 0 || code >= WireCounters::kMaxErrorCode) continue;
    out += "skylane_errors_total{code=\"" + codes->value(i)->name() + "\"} " +
           std::to_string(wire_.errors[static_cast<std::size_t>(code)]) + "\n";
  }
  Metric(out, "skylane_evictions_total", "counter",
         "Clients whose drones were released after evict_after_timeouts step timeouts.",
         wire_.errors[wire::EVICTED]);
  Metric(out, "skylane_slow_consumer_drops_total", "counter",
         "Connections dropped because they did not read (SLOW_CONSUMER).",
         wire_.slow_consumer_drops);
  Metric(out, "skylane_map_load_failures_total", "counter",
         "Maps a CreateRoom named that could not be loaded.", map_load_failures);
  Metric(out, "skylane_viewers_dropped_total", "counter",
         "WebSocket viewers dropped because they did not read.",
         server.http() != nullptr ? server.http()->viewers_dropped() : 0);
  return out;
}

}  // namespace skylane::server
