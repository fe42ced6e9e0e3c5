#include "common/lifelong/order.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "common/core/file_read.h"
#include "common/core/rng.h"

namespace skylane {

namespace {

constexpr uint64_t kMaxOrdersFileBytes = 64ull << 20;
constexpr int kMaxOrders = 10'000'000;

// Knuth's Poisson sampler (λ is small: a step's share of the rate).
int Poisson(Rng& rng, double lambda) {
  const double limit = std::exp(-lambda);
  int k = 0;
  double p = rng.UniformReal();
  while (p > limit) {
    ++k;
    p *= rng.UniformReal();
  }
  return k;
}

[[noreturn]] void Fail(const std::string& what, int line, const std::string& message) {
  throw std::invalid_argument(what + ":" + std::to_string(line) + ": " + message);
}

int ParseInt(const std::string& text, const std::string& what, int line, const std::string& field) {
  size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(text, &used);
  } catch (const std::exception&) {
    Fail(what, line, field + ": '" + text + "' is not an integer");
  }
  while (used < text.size() && std::isspace(static_cast<unsigned char>(text[used]))) ++used;
  if (used != text.size()) Fail(what, line, field + ": '" + text + "' is not an integer");
  if (v < -1 || v > 2'000'000'000) Fail(what, line, field + ": " + text + " is out of range");
  return static_cast<int>(v);
}

void Check(const Order& o, const std::string& what, int line, int num_nodes) {
  if (o.arrival < 0) Fail(what, line, "step: " + std::to_string(o.arrival) + " is negative");
  if (o.pickup < 0 || o.pickup >= num_nodes) {
    Fail(what, line,
         "pickup: " + std::to_string(o.pickup) + " is not a node (0.." +
             std::to_string(num_nodes - 1) + ")");
  }
  if (o.dropoff < 0 || o.dropoff >= num_nodes) {
    Fail(what, line,
         "dropoff: " + std::to_string(o.dropoff) + " is not a node (0.." +
             std::to_string(num_nodes - 1) + ")");
  }
  if (o.pickup == o.dropoff)
    Fail(what, line, "dropoff: equals the pickup " + std::to_string(o.pickup));
  if (o.deadline != -1 && o.deadline < o.arrival) {
    Fail(what, line,
         "deadline: " + std::to_string(o.deadline) + " is before the step " +
             std::to_string(o.arrival));
  }
}

}  // namespace

std::vector<Order> GenerateOrders(int num_nodes, const OrderStreamConfig& config, int horizon) {
  if (num_nodes < 2) throw std::invalid_argument("orders need a map of at least 2 nodes");
  if (!(config.rate_per_1000_steps > 0) || config.rate_per_1000_steps > 1e6) {
    throw std::invalid_argument("order rate must be in (0, 1e6] per 1,000 steps, got " +
                                std::to_string(config.rate_per_1000_steps));
  }
  if (horizon < 0) throw std::invalid_argument("order horizon must be >= 0");
  for (NodeId d : config.depots) {
    if (d < 0 || d >= num_nodes) {
      throw std::invalid_argument("depot " + std::to_string(d) + " is not a node");
    }
  }
  Rng rng(MixSeed(config.seed, 0x6f72646572ull));  // "order"
  const double lambda = config.rate_per_1000_steps / 1000.0;
  std::vector<Order> out;
  for (int t = 0; t < horizon; ++t) {
    const int k = Poisson(rng, lambda);
    for (int j = 0; j < k; ++j) {
      if (static_cast<int>(out.size()) >= kMaxOrders) {
        throw std::invalid_argument("more than " + std::to_string(kMaxOrders) + " orders");
      }
      Order o;
      o.id = static_cast<int>(out.size());
      o.arrival = t;
      o.pickup = config.depots.empty() ? static_cast<NodeId>(rng.Uniform(num_nodes))
                                       : config.depots[rng.Uniform(config.depots.size())];
      o.dropoff = static_cast<NodeId>(rng.Uniform(num_nodes - 1));
      if (o.dropoff >= o.pickup) ++o.dropoff;  // uniform over the other nodes
      o.deadline = config.deadline_steps > 0 ? t + config.deadline_steps : -1;
      out.push_back(o);
    }
  }
  return out;
}

std::vector<Order> ParseOrders(const std::string& text, const std::string& what, int num_nodes) {
  std::vector<Order> out;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  bool header_seen = false;
  bool json_lines = false;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    if (!header_seen) {
      header_seen = true;
      json_lines = line[first] == '{';
      if (!json_lines) {
        std::string h = line.substr(first);
        h.erase(std::remove(h.begin(), h.end(), ' '), h.end());
        if (h != "step,pickup,dropoff" && h != "step,pickup,dropoff,deadline") {
          Fail(what, number, "expected the header step,pickup,dropoff[,deadline], got '" + h + "'");
        }
        continue;
      }
    }
    if (static_cast<int>(out.size()) >= kMaxOrders) {
      Fail(what, number, "more than " + std::to_string(kMaxOrders) + " orders");
    }
    Order o;
    o.id = static_cast<int>(out.size());
    if (json_lines) {
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(line);
      } catch (const std::exception& e) {
        Fail(what, number, std::string("not a JSON object: ") + e.what());
      }
      if (!j.is_object()) Fail(what, number, "not a JSON object");
      auto get = [&](const char* key, bool required, int fallback) {
        const auto it = j.find(key);
        if (it == j.end()) {
          if (required) Fail(what, number, std::string(key) + ": missing");
          return fallback;
        }
        if (!it->is_number_integer()) Fail(what, number, std::string(key) + ": not an integer");
        const auto v = it->get<int64_t>();
        if (v < -1 || v > 2'000'000'000) Fail(what, number, std::string(key) + ": out of range");
        return static_cast<int>(v);
      };
      o.arrival = get("step", true, 0);
      o.pickup = get("pickup", true, 0);
      o.dropoff = get("dropoff", true, 0);
      o.deadline = get("deadline", false, -1);
    } else {
      std::vector<std::string> fields;
      std::stringstream row(line);
      std::string f;
      while (std::getline(row, f, ',')) fields.push_back(f);
      if (fields.size() < 3 || fields.size() > 4) {
        Fail(what, number,
             "expected 3 or 4 fields (step,pickup,dropoff[,deadline]), got " +
                 std::to_string(fields.size()));
      }
      o.arrival = ParseInt(fields[0], what, number, "step");
      o.pickup = ParseInt(fields[1], what, number, "pickup");
      o.dropoff = ParseInt(fields[2], what, number, "dropoff");
      o.deadline = fields.size() == 4 && !fields[3].empty()
                       ? ParseInt(fields[3], what, number, "deadline")
                       : -1;
    }
    Check(o, what, number, num_nodes);
    if (!out.empty() && o.arrival < out.back().arrival) {
      Fail(what, number,
           "step: " + std::to_string(o.arrival) +
               " is before the previous order's (orders are sorted by step)");
    }
    out.push_back(o);
  }
  return out;
}

std::vector<Order> ReadOrders(const std::string& path, int num_nodes) {
  return ParseOrders(ReadRegularFile(path, kMaxOrdersFileBytes, "orders file"), path, num_nodes);
}

}  // namespace skylane
