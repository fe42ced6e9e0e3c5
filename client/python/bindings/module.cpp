// The skylane._core extension: maps, observation encoding, one in-process world shaped like a
// PettingZoo ParallelEnv, and the batched VectorEnv (stepping with the GIL released).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "common/core/graph.h"
#include "common/core/rules.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/env/observation.h"
#include "common/env/vector_env.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/lifelong/order.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"
#include "drp_env.h"
#include "drp_vector_env.h"

namespace py = pybind11;

namespace skylane {
namespace {

constexpr int kStateColumns = 7;  // columns of a drone-state array, see StatesFromArray

// A loaded map as Python sees it.
struct PyMap {
  std::string name;
  std::shared_ptr<const Graph> graph;
  int default_max_steps = 100;
};

std::shared_ptr<PyMap> MakeMap(std::string name, std::shared_ptr<const Graph> graph) {
  auto m = std::make_shared<PyMap>();
  m->name = std::move(name);
  m->graph = std::move(graph);
  m->default_max_steps = DefaultMaxSteps(ShortestPaths(m->graph));
  return m;
}

std::shared_ptr<PyMap> LoadPyMap(const std::string& name_or_path) {
  Map map = LoadMap(ResolveMapPath(name_or_path));
  return MakeMap(map.name, map.graph);
}

// A map rebuilt from what a server sends (RoomJoined.map): node coordinates and edge costs.
// Every error names the entry: ValueError "Map.from_parts: nodes[3]: coordinates must be finite".
std::shared_ptr<PyMap> MapFromParts(const std::string& name, double step_length,
                                    const std::vector<std::pair<double, double>>& nodes,
                                    const std::vector<std::tuple<int, int, double>>& edges) {
  const std::string what = "Map.from_parts: ";
  std::shared_ptr<Graph> graph;
  try {
    graph = std::make_shared<Graph>(step_length);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(what + e.what());
  }
  for (size_t i = 0; i < nodes.size(); ++i) {
    try {
      graph->AddNode(Node{"", nodes[i].first, nodes[i].second});
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(what + "nodes[" + std::to_string(i) + "]: " + e.what());
    }
  }
  for (size_t i = 0; i < edges.size(); ++i) {
    const auto& [u, v, cost] = edges[i];
    try {
      graph->AddEdge(u, v, cost);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(what + "edges[" + std::to_string(i) + "]: " + e.what());
    }
  }
  return MakeMap(name, graph);
}

// max_steps 0 is the map's default; a negative one is refused (ValueError), as is one beyond
// kMaxEpisodeSteps (by the World).
WorldConfig MakeConfig(const PyMap& map, int64_t max_steps, bool vanish_at_goal,
                       const std::string& on_collision) {
  if (max_steps < 0 || max_steps > kMaxEpisodeSteps) {
    throw std::invalid_argument("max_steps must be 0 (the map's default) or 1.." +
                                std::to_string(kMaxEpisodeSteps) + ", got " +
                                std::to_string(max_steps));
  }
  WorldConfig c;
  c.vanish_at_goal = vanish_at_goal;
  c.on_collision = ParseCollisionMode(on_collision);
  c.max_steps = max_steps > 0 ? static_cast<int>(max_steps) : map.default_max_steps;
  return c;
}

// A node id from an integer of any width, never truncated: one outside int32 becomes the nearest
// int32 (INT32_MAX or INT32_MIN), which no graph has as a node, so the World treats it as the
// invalid action it is (the drone waits; an invalid_action event) instead of flying to
// `value mod 2^32`.
constexpr NodeId SaturatedNodeId(long long v) {
  if (v > std::numeric_limits<NodeId>::max()) return std::numeric_limits<NodeId>::max();
  if (v < std::numeric_limits<NodeId>::min()) return std::numeric_limits<NodeId>::min();
  return static_cast<NodeId>(v);
}
static_assert(SaturatedNodeId((1LL << 32) + 1) == std::numeric_limits<NodeId>::max());
static_assert(SaturatedNodeId(-(1LL << 40)) == std::numeric_limits<NodeId>::min());

// An action a Python object gives: an int (or anything with __index__: numpy integers); a float,
// None or a string raises TypeError naming the agent.
NodeId ActionFromPython(PyObject* a, const py::str& agent) {
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(a, &overflow);
  if (v == -1 && PyErr_Occurred()) {
    if (!PyErr_ExceptionMatches(PyExc_TypeError)) throw py::error_already_set();
    PyErr_Clear();
    throw py::type_error("ParallelEnv.step: the action of " + agent.cast<std::string>() +
                         " must be an integer node id, got " + std::string(Py_TYPE(a)->tp_name));
  }
  if (overflow > 0) return std::numeric_limits<NodeId>::max();
  if (overflow < 0) return std::numeric_limits<NodeId>::min();
  return SaturatedNodeId(v);
}

using IdArray = py::array_t<int32_t, py::array::c_style | py::array::forcecast>;

// An integer array of any width as int32 node ids (or env ids), values outside int32 saturated
// as SaturatedNodeId does (so they stay out of range and are refused or treated as invalid,
// never wrapped). Floats, bools, objects (None, ragged lists) raise TypeError.
IdArray IdsFromPython(const py::handle& obj, const std::string& what) {
  py::array a = py::array::ensure(obj);
  if (!a)
    throw py::type_error(what + " must be an integer array, got " +
                         std::string(Py_TYPE(obj.ptr())->tp_name));
  const char kind = a.dtype().kind();
  const auto width = a.dtype().itemsize();
  if (kind != 'i' && kind != 'u') {
    throw py::type_error(what + " must be integers (node ids), got an array of " +
                         py::str(a.dtype()).cast<std::string>());
  }
  if ((kind == 'i' && width <= 4) || (kind == 'u' && width <= 2)) return IdArray::ensure(a);
  IdArray out(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()));
  int32_t* dst = out.mutable_data();
  if (kind == 'i') {
    const auto wide = py::array_t<int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
    const int64_t* src = wide.data();
    for (py::ssize_t i = 0; i < wide.size(); ++i) dst[i] = SaturatedNodeId(src[i]);
  } else {
    const auto wide = py::array_t<uint64_t, py::array::c_style | py::array::forcecast>::ensure(a);
    const uint64_t* src = wide.data();
    for (py::ssize_t i = 0; i < wide.size(); ++i) {
      dst[i] = src[i] > static_cast<uint64_t>(std::numeric_limits<NodeId>::max())
                   ? std::numeric_limits<NodeId>::max()
                   : static_cast<NodeId>(src[i]);
    }
  }
  return out;
}

// Drone states from an int array [drones][7]: node, next (-1 = AT node), progress, edge_steps,
// goal, status (0 active, 1 arrived, 2 crashed), start.
std::vector<DroneState> StatesFromArray(
    const PyMap& map, const py::array_t<int32_t, py::array::c_style | py::array::forcecast>& a) {
  if (a.ndim() != 2 || a.shape(1) != kStateColumns) {
    throw std::invalid_argument("encode: states must have shape (drones, 7)");
  }
  std::vector<DroneState> out(a.shape(0));
  auto r = a.unchecked<2>();
  const int n = map.graph->NumNodes();
  for (size_t d = 0; d < out.size(); ++d) {
    DroneState& s = out[d];
    s.pos.node = r(d, 0);
    s.pos.next = r(d, 1) < 0 ? kNoNode : r(d, 1);
    s.pos.progress = r(d, 2);
    s.pos.edge_steps = r(d, 3);
    s.goal = r(d, 4);
    s.start = r(d, 6);
    const int st = r(d, 5);
    s.status =
        st == 1 ? DroneStatus::kArrived : (st == 2 ? DroneStatus::kCrashed : DroneStatus::kActive);
    auto bad = [&](NodeId v) { return v < 0 || v >= n; };
    if (bad(s.pos.node) || bad(s.goal) || bad(s.start) || (s.pos.OnEdge() && bad(s.pos.next))) {
      throw std::invalid_argument("encode: drone " + std::to_string(d) + ": node id outside 0.." +
                                  std::to_string(n - 1));
    }
  }
  return out;
}

py::array_t<int32_t> StatesToArray(const std::vector<DroneState>& drones) {
  py::array_t<int32_t> a({static_cast<py::ssize_t>(drones.size()), py::ssize_t{kStateColumns}});
  auto w = a.mutable_unchecked<2>();
  for (size_t d = 0; d < drones.size(); ++d) {
    const DroneState& s = drones[d];
    w(d, 0) = s.pos.node;
    w(d, 1) = s.pos.next;
    w(d, 2) = s.pos.progress;
    w(d, 3) = s.pos.edge_steps;
    w(d, 4) = s.goal;
    w(d, 5) = static_cast<int32_t>(s.status);
    w(d, 6) = s.start;
  }
  return a;
}

// One in-process world with the PettingZoo parallel API, built in C++ so a step of a few drones
// costs a few microseconds: dicts keyed by the agent names, a fresh array per observation.
class ParallelCore {
 public:
  ParallelCore(std::shared_ptr<PyMap> map, int num_drones, int64_t max_steps, bool vanish_at_goal,
               const std::string& on_collision, const std::string& observation, uint64_t seed)
      : map_(std::move(map)),
        world_(map_->graph, MakeConfig(*map_, max_steps, vanish_at_goal, on_collision)),
        encoder_(map_->graph, ParseObservationMode(observation), num_drones, vanish_at_goal),
        num_drones_(num_drones),
        seed_(seed) {
    if (num_drones < 1 || num_drones > map_->graph->NumNodes()) {
      throw std::invalid_argument("ParallelEnv: num_drones " + std::to_string(num_drones) +
                                  " outside 1.." + std::to_string(map_->graph->NumNodes()));
    }
    for (int d = 0; d < num_drones; ++d) {
      names_.push_back(py::str("drone_" + std::to_string(d)));
    }
    key_mask_ = py::str("action_mask");
    mapping_ = py::module_::import("collections.abc").attr("Mapping");
    actions_.resize(num_drones);
  }

  py::tuple Reset(std::optional<uint64_t> seed) {
    if (seed) {
      seed_ = *seed;
      episode_ = 0;
    } else if (started_) {
      ++episode_;
    }
    started_ = true;
    world_.Reset(GenerateTask(map_->graph->NumNodes(), num_drones_, seed_, episode_));
    live_.assign(num_drones_, true);
    py::dict obs, infos;
    for (int d = 0; d < num_drones_; ++d) {
      obs[names_[d]] = Observation(d);
      py::dict info;
      info[key_mask_] = Mask(d);
      infos[names_[d]] = info;
    }
    return py::make_tuple(obs, infos);
  }

  py::tuple Step(const py::object& actions) {
    if (world_.done()) throw std::logic_error("ParallelEnv.step: the episode is over; reset()");
    const auto& drones = world_.drones();
    const bool is_dict = PyDict_Check(actions.ptr());
    if (!is_dict) {
      // A list, None or a number is no mapping of agents to actions: refused, not read as "every
      // drone waits".
      const int is_mapping = PyObject_IsInstance(actions.ptr(), mapping_.ptr());
      if (is_mapping < 0) throw py::error_already_set();
      if (is_mapping == 0) {
        throw py::type_error(
            "ParallelEnv.step: actions must be a dict {agent name: node id}, got " +
            std::string(Py_TYPE(actions.ptr())->tp_name));
      }
    }
    for (int d = 0; d < num_drones_; ++d) {
      actions_[d] = IdleAction(drones[d]);
      if (!live_[d]) continue;
      PyObject* a = nullptr;
      if (is_dict) {
        a = PyDict_GetItem(actions.ptr(), names_[d].ptr());  // borrowed
      } else if (PyMapping_HasKey(actions.ptr(), names_[d].ptr())) {
        a = PyObject_GetItem(actions.ptr(), names_[d].ptr());
        Py_XDECREF(a);  // the mapping keeps it alive for this call
      }
      if (a == nullptr) continue;  // a live agent without an action waits
      actions_[d] = ActionFromPython(a, names_[d]);
    }
    const StepResult r = world_.Step(actions_);
    py::dict obs, rewards, terms, truncs, infos;
    py::float_ team(r.team_reward);
    for (int d = 0; d < num_drones_; ++d) {
      if (!live_[d]) continue;
      const bool terminated = world_.terminated() || !drones[d].Active();
      const bool truncated = !terminated && world_.truncated();
      obs[names_[d]] = Observation(d);
      rewards[names_[d]] = py::float_(r.rewards[d]);
      terms[names_[d]] = py::bool_(terminated);
      truncs[names_[d]] = py::bool_(truncated);
      py::dict info;
      info[key_mask_] = Mask(d);
      infos[names_[d]] = info;
      if (terminated || truncated) live_[d] = false;
    }
    last_ = r;
    return py::make_tuple(obs, rewards, terms, truncs, infos);
  }

  py::list Agents() const {
    py::list out;
    for (int d = 0; d < num_drones_; ++d) {
      if (live_[d]) out.append(names_[d]);
    }
    return out;
  }
  py::list PossibleAgents() const {
    py::list out;
    for (const py::str& n : names_) out.append(n);
    return out;
  }
  const World& world() const { return world_; }
  int obs_size() const { return encoder_.size(); }
  const StepResult& last() const { return last_; }
  uint64_t seed() const { return seed_; }
  int episode() const { return static_cast<int>(episode_); }
  std::shared_ptr<PyMap> map() const { return map_; }

 private:
  py::array_t<float> Observation(int d) const {
    py::array_t<float> a(encoder_.size());
    encoder_.Write(world_.drones(), d, world_.step(), a.mutable_data());
    return a;
  }
  py::array_t<int8_t> Mask(int d) const {
    py::array_t<int8_t> a(map_->graph->NumNodes());
    int8_t* m = a.mutable_data();
    const DroneState& s = world_.drones()[d];
    if (world_.done() || !s.Active()) {
      std::memset(m, 0, map_->graph->NumNodes());
    } else {
      encoder_.WriteMask(s, reinterpret_cast<uint8_t*>(m));
    }
    return a;
  }

  std::shared_ptr<PyMap> map_;
  World world_;
  ObservationEncoder encoder_;
  int num_drones_;
  uint64_t seed_;
  uint64_t episode_ = 0;
  bool started_ = false;  // reset() without a seed starts episode 0 the first time
  std::vector<py::str> names_;
  py::str key_mask_;
  py::object mapping_;  // collections.abc.Mapping
  std::vector<bool> live_;
  std::vector<NodeId> actions_;
  StepResult last_;
};

// VectorEnv arrays: copies of the rows of `ids` (every world when ids is empty), as Out (bool
// for the 0/1 byte flags: same size, so a plain copy).
template <typename Out = void, typename T>
auto Gather(const std::vector<T>& src, const std::vector<int32_t>& ids, int n_envs,
            std::vector<py::ssize_t> inner) {
  using O = std::conditional_t<std::is_void_v<Out>, T, Out>;
  static_assert(sizeof(O) == sizeof(T));
  size_t width = 1;
  for (py::ssize_t s : inner) width *= static_cast<size_t>(s);
  const size_t rows = ids.empty() ? static_cast<size_t>(n_envs) : ids.size();
  std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(rows)};
  shape.insert(shape.end(), inner.begin(), inner.end());
  py::array_t<O> out(shape);
  void* dst = out.mutable_data();
  if (ids.empty()) {
    std::memcpy(dst, src.data(), src.size() * sizeof(T));
  } else {
    for (size_t r = 0; r < ids.size(); ++r) {
      std::memcpy(static_cast<char*>(dst) + r * width * sizeof(T),
                  src.data() + static_cast<size_t>(ids[r]) * width, width * sizeof(T));
    }
  }
  return out;
}

// The lifelong arguments of a VectorEnv (docs/PYTHON.md#lifelong-delivery), as Python gives them.
struct LifelongArgs {
  std::string mode = "oneshot";  // "oneshot" | "lifelong"
  int64_t horizon = 1000;
  double order_rate = 50.0;                                            // per 1,000 steps
  std::vector<std::tuple<int64_t, int64_t, int64_t, int64_t>> orders;  // step, pickup, dropoff,
                                                                       // deadline (-1: none)
  std::string orders_file;                                             // read per map when set
  std::vector<int64_t> depots;
  int64_t deadline_steps = 0;
  std::string assigner = "nearest";
};

// The orders `args` give, checked against `map`. Errors name the entry and the value:
// "VectorEnv: orders[2]: dropoff 99 is not a node of near-grid9 (0..8)".
std::vector<Order> OrdersFor(const LifelongArgs& args, const PyMap& map) {
  const int n = map.graph->NumNodes();
  if (!args.orders_file.empty()) return ReadOrders(args.orders_file, n);
  std::vector<Order> out;
  for (size_t k = 0; k < args.orders.size(); ++k) {
    const auto& [step, pickup, dropoff, deadline] = args.orders[k];
    const std::string where = "VectorEnv: orders[" + std::to_string(k) + "]: ";
    auto node = [&](const char* field, int64_t v) {
      if (v < 0 || v >= n) {
        throw std::invalid_argument(where + field + " " + std::to_string(v) + " is not a node of " +
                                    map.name + " (0.." + std::to_string(n - 1) + ")");
      }
    };
    if (step < 0 || step > kMaxEpisodeSteps) {
      throw std::invalid_argument(where + "step " + std::to_string(step) + " outside 0.." +
                                  std::to_string(kMaxEpisodeSteps));
    }
    node("pickup", pickup);
    node("dropoff", dropoff);
    if (pickup == dropoff) {
      throw std::invalid_argument(where + "dropoff " + std::to_string(dropoff) +
                                  " equals the pickup");
    }
    if (deadline != -1 && (deadline < step || deadline > kMaxEpisodeSteps)) {
      throw std::invalid_argument(where + "deadline " + std::to_string(deadline) +
                                  " must be -1 (none) or step.." +
                                  std::to_string(kMaxEpisodeSteps));
    }
    if (!out.empty() && step < out.back().arrival) {
      throw std::invalid_argument(where + "step " + std::to_string(step) +
                                  " comes before the previous order's " +
                                  std::to_string(out.back().arrival) + " (orders must be sorted)");
    }
    Order o;
    o.id = static_cast<int>(k);
    o.arrival = static_cast<int>(step);
    o.pickup = static_cast<NodeId>(pickup);
    o.dropoff = static_cast<NodeId>(dropoff);
    o.deadline = static_cast<int>(deadline);
    out.push_back(o);
  }
  return out;
}

// The lifelong config of a world on `map`, or nothing in one-shot mode.
std::optional<LifelongConfig> LifelongFor(const LifelongArgs& args, const PyMap& map) {
  if (args.mode == "oneshot") return std::nullopt;
  if (args.mode != "lifelong") {
    throw std::invalid_argument("VectorEnv: mode must be 'oneshot' or 'lifelong', got '" +
                                args.mode + "'");
  }
  LifelongConfig lc;
  lc.assigner = args.assigner;
  lc.orders = OrdersFor(args, map);
  lc.stream.rate_per_1000_steps = args.order_rate;
  for (int64_t d : args.depots) {
    if (d < 0 || d >= map.graph->NumNodes()) {
      throw std::invalid_argument("VectorEnv: depots: " + std::to_string(d) + " is not a node of " +
                                  map.name + " (0.." + std::to_string(map.graph->NumNodes() - 1) +
                                  ")");
    }
    lc.stream.depots.push_back(static_cast<NodeId>(d));
  }
  if (args.deadline_steps < 0 || args.deadline_steps > kMaxEpisodeSteps) {
    throw std::invalid_argument("VectorEnv: deadline_steps must be 0 (none) or 1.." +
                                std::to_string(kMaxEpisodeSteps) + ", got " +
                                std::to_string(args.deadline_steps));
  }
  lc.stream.deadline_steps = static_cast<int>(args.deadline_steps);
  return lc;
}

py::dict StatsDict(const LifelongRules& rules, const World& world) {
  const LifelongStats& s = rules.stats();
  auto mean = [](const std::vector<int>& v) {
    double sum = 0;
    for (int x : v) sum += x;
    return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
  };
  py::dict d;
  d["steps"] = world.step();
  d["deliveries"] = s.delivered;
  d["deliveries_per_1000_steps"] =
      world.step() > 0 ? 1000.0 * static_cast<double>(s.delivered) / world.step() : 0.0;
  d["mean_service_steps"] = mean(s.service_steps);
  d["mean_wait_steps"] = mean(s.wait_steps);
  d["service_steps"] = s.service_steps;
  d["wait_steps"] = s.wait_steps;
  d["deadline_misses"] = rules.DeadlineMisses(world.step());
  d["orders_released"] = s.released;
  d["orders_assigned"] = s.assigned;
  d["orders_picked_up"] = s.picked_up;
  d["orders_open_at_end"] = s.released - s.delivered - s.dropped;
  d["orders_dropped"] = s.dropped;
  d["orders_waiting"] = static_cast<int64_t>(rules.waiting().size());
  d["collisions"] = s.collisions;
  d["ended_by_collision"] = world.terminated();
  d["idle_fraction"] = s.drone_steps > 0 ? static_cast<double>(s.idle_drone_steps) /
                                               static_cast<double>(s.drone_steps)
                                         : 0.0;
  d["longest_stuck_steps"] = s.longest_stuck;
  return d;
}

class PyVectorEnv {
 public:
  PyVectorEnv(const std::vector<std::shared_ptr<PyMap>>& maps, const std::vector<int>& drones,
              int64_t max_steps, bool vanish_at_goal, const std::string& on_collision,
              const std::string& observation, uint64_t seed, int num_threads, int batch_size,
              int spin_us, const LifelongArgs& lifelong) {
    if (maps.size() != drones.size()) {
      throw std::invalid_argument("VectorEnv: " + std::to_string(maps.size()) + " maps but " +
                                  std::to_string(drones.size()) + " drone counts");
    }
    if (lifelong.mode == "lifelong" &&
        (lifelong.horizon < 1 || lifelong.horizon > kMaxEpisodeSteps)) {
      throw std::invalid_argument("VectorEnv: horizon must be 1.." +
                                  std::to_string(kMaxEpisodeSteps) + ", got " +
                                  std::to_string(lifelong.horizon));
    }
    std::vector<WorldSpec> specs;
    for (size_t i = 0; i < maps.size(); ++i) {
      WorldSpec s;
      s.graph = maps[i]->graph;
      s.num_drones = drones[i];
      s.lifelong = LifelongFor(lifelong, *maps[i]);
      s.config = MakeConfig(*maps[i], s.lifelong ? lifelong.horizon : max_steps,
                            s.lifelong ? false : vanish_at_goal, on_collision);
      s.seed = seed + i;
      specs.push_back(s);
    }
    lifelong_ = lifelong.mode == "lifelong";
    VectorEnvConfig config;
    config.observation = ParseObservationMode(observation);
    config.num_threads = num_threads;
    config.batch_size = batch_size;
    config.spin_us = spin_us;
    env_ = std::make_unique<VectorEnv>(std::move(specs), config);
    maps_ = maps;
  }

  py::tuple Reset(std::optional<uint64_t> seed) {
    {
      py::gil_scoped_release release;
      env_->Reset(seed);
    }
    py::tuple t = Output({});
    return py::make_tuple(t[0], t[4]);
  }

  py::tuple Step(const py::object& action_obj) {
    const IdArray actions = IdsFromPython(action_obj, "VectorEnv.step: actions");
    CheckActions(actions, env_->num_envs());
    const int32_t* a = actions.data();
    {
      py::gil_scoped_release release;
      env_->Step(a);
    }
    return Output({});
  }

  void Send(const py::object& action_obj, const py::object& env_ids) {
    const IdArray actions = IdsFromPython(action_obj, "VectorEnv.send: actions");
    std::vector<int32_t> ids;
    if (!env_ids.is_none()) {
      const IdArray e = IdsFromPython(env_ids, "VectorEnv.send: env_ids");
      if (e.ndim() != 1) throw std::invalid_argument("VectorEnv.send: env_ids must be 1-D");
      ids.assign(e.data(), e.data() + e.shape(0));
    } else {
      for (int i = 0; i < env_->num_envs(); ++i) ids.push_back(i);
    }
    CheckActions(actions, static_cast<int>(ids.size()));
    const int32_t* a = actions.data();
    py::gil_scoped_release release;
    env_->Send(a, ids.data(), static_cast<int>(ids.size()));
  }

  py::tuple Recv() {
    std::vector<int32_t> ids;
    {
      py::gil_scoped_release release;
      ids = env_->Recv();
    }
    return Output(ids);
  }

  int num_envs() const { return env_->num_envs(); }
  int max_drones() const { return env_->max_drones(); }
  int max_nodes() const { return env_->max_nodes(); }
  int obs_size() const { return env_->obs_size(); }
  int batch_size() const { return env_->batch_size(); }
  int num_threads() const { return env_->num_threads(); }
  const World& world(int i) const {
    if (i < 0 || i >= env_->num_envs())
      throw py::index_error("VectorEnv: no world " + std::to_string(i));
    return env_->world(i);
  }
  std::shared_ptr<PyMap> map(int i) const { return maps_.at(i); }
  bool lifelong() const { return lifelong_; }

  // Per world (or world `env`): the lifelong stats of its current episode (the one that just
  // ended, right after a step with done, until the autoreset).
  py::object LifelongStats(std::optional<int> env) const {
    auto one = [this](int i) -> py::object {
      const LifelongRules& rules = Rules(i, "lifelong_stats");
      return StatsDict(rules, env_->world(i));
    };
    if (env) return one(*env);
    py::list out;
    for (int i = 0; i < env_->num_envs(); ++i) out.append(one(i));
    return out;
  }

  // Per world (or world `env`): the order events of its last reset or step, as tuples
  // (kind, order, drone, node) with kind "assigned" | "picked_up" | "delivered" | "dropped".
  py::object OrderEvents(std::optional<int> env) const {
    auto one = [this](int i) -> py::object {
      Rules(i, "order_events");
      py::list events;
      for (const OrderEvent& e : env_->order_events(i)) {
        events.append(py::make_tuple(ToString(e.kind), e.order, e.drone, e.node));
      }
      return events;
    };
    if (env) return one(*env);
    py::list out;
    for (int i = 0; i < env_->num_envs(); ++i) out.append(one(i));
    return out;
  }

  // Per world (or world `env`): its current episode's orders, (step, pickup, dropoff, deadline).
  py::object Orders(std::optional<int> env) const {
    auto one = [this](int i) -> py::object {
      py::list orders;
      for (const Order& o : Rules(i, "orders").orders()) {
        orders.append(py::make_tuple(o.arrival, o.pickup, o.dropoff, o.deadline));
      }
      return orders;
    };
    if (env) return one(*env);
    py::list out;
    for (int i = 0; i < env_->num_envs(); ++i) out.append(one(i));
    return out;
  }

 private:
  const LifelongRules& Rules(int i, const char* what) const {
    if (!lifelong_) {
      throw std::logic_error(std::string("VectorEnv.") + what +
                             ": the env is not in mode='lifelong'");
    }
    if (i < 0 || i >= env_->num_envs())
      throw py::index_error("VectorEnv: no world " + std::to_string(i));
    if (env_->busy(i)) {
      throw std::logic_error(std::string("VectorEnv.") + what + ": world " + std::to_string(i) +
                             " was sent and not received yet");
    }
    return *env_->lifelong(i);
  }

  void CheckActions(const IdArray& a, int rows) const {
    if (a.ndim() != 2 || a.shape(0) != rows || a.shape(1) != env_->max_drones()) {
      throw std::invalid_argument("VectorEnv: actions must have shape (" + std::to_string(rows) +
                                  ", " + std::to_string(env_->max_drones()) + ")");
    }
  }

  py::tuple Output(const std::vector<int32_t>& ids) const {
    const VectorRows& r = env_->rows();
    const int n = env_->num_envs();
    const py::ssize_t d = env_->max_drones();
    py::dict info;
    info["action_mask"] = Gather<bool>(r.mask, ids, n, {d, env_->max_nodes()});
    info["legal_actions"] = Gather(r.legal, ids, n, {d, env_->max_legal()});
    info["num_legal"] = Gather(r.num_legal, ids, n, {d});
    info["active"] = Gather<bool>(r.active, ids, n, {d});
    info["team_reward"] = Gather(r.team_reward, ids, n, {});
    info["done"] = Gather<bool>(r.done, ids, n, {});
    info["first"] = Gather<bool>(r.first, ids, n, {});
    info["episode"] = Gather(r.episode, ids, n, {});
    info["step"] = Gather(r.step, ids, n, {});
    info["team_cost"] = Gather(r.team_cost, ids, n, {});
    info["arrived"] = Gather(r.arrived, ids, n, {});
    info["collisions"] = Gather(r.collisions, ids, n, {});
    info["num_drones"] = Gather(r.num_drones, ids, n, {});
    if (lifelong_) info["deliveries"] = Gather(r.deliveries, ids, n, {});
    py::array_t<int32_t> env_id(ids.empty() ? n : static_cast<py::ssize_t>(ids.size()));
    for (py::ssize_t i = 0; i < env_id.shape(0); ++i) {
      env_id.mutable_data()[i] = ids.empty() ? static_cast<int32_t>(i) : ids[i];
    }
    info["env_id"] = env_id;
    return py::make_tuple(Gather(r.obs, ids, n, {d, env_->obs_size()}),
                          Gather(r.reward, ids, n, {d}), Gather<bool>(r.terminated, ids, n, {d}),
                          Gather<bool>(r.truncated, ids, n, {d}), info);
  }

  std::unique_ptr<VectorEnv> env_;
  std::vector<std::shared_ptr<PyMap>> maps_;
  bool lifelong_ = false;
};

}  // namespace
}  // namespace skylane

PYBIND11_MODULE(_core, m) {
  using namespace skylane;
  m.doc() = "skylane's C++ world in process (see docs/PYTHON.md); use the skylane package";

  py::register_exception<MapError>(m, "MapError", PyExc_ValueError);

  py::class_<PyMap, std::shared_ptr<PyMap>>(m, "Map")
      .def_static("load", &LoadPyMap, py::arg("name_or_path"),
                  "A map file, or the name of a shipped map (near-grid9, aoba18, ...)")
      .def_static("from_parts", &MapFromParts, py::arg("name"), py::arg("step_length"),
                  py::arg("nodes"), py::arg("edges"),
                  "A map from node coordinates [(x, y)] and edges [(u, v, cost)]")
      .def_property_readonly("name", [](const PyMap& p) { return p.name; })
      .def_property_readonly("num_nodes", [](const PyMap& p) { return p.graph->NumNodes(); })
      .def_property_readonly("num_edges", [](const PyMap& p) { return p.graph->NumEdges(); })
      .def_property_readonly("step_length", [](const PyMap& p) { return p.graph->step_length(); })
      .def_property_readonly("default_max_steps",
                             [](const PyMap& p) { return p.default_max_steps; })
      .def_property_readonly("node_xy",
                             [](const PyMap& p) {
                               py::array_t<double> a({p.graph->NumNodes(), 2});
                               auto w = a.mutable_unchecked<2>();
                               for (int i = 0; i < p.graph->NumNodes(); ++i) {
                                 w(i, 0) = p.graph->node(i).x;
                                 w(i, 1) = p.graph->node(i).y;
                               }
                               return a;
                             })
      .def_property_readonly(
          "edges",
          [](const PyMap& p) {
            py::array_t<int32_t> a({p.graph->NumEdges(), 3});
            auto w = a.mutable_unchecked<2>();
            for (int i = 0; i < p.graph->NumEdges(); ++i) {
              w(i, 0) = p.graph->edge(i).u;
              w(i, 1) = p.graph->edge(i).v;
              w(i, 2) = p.graph->edge(i).steps;
            }
            return a;
          },
          "(u, v, steps) per edge");

  py::class_<ObservationEncoder, std::shared_ptr<ObservationEncoder>>(m, "ObservationEncoder")
      .def(py::init([](const std::shared_ptr<PyMap>& map, const std::string& mode, int max_drones,
                       bool vanish_at_goal) {
             return std::make_shared<ObservationEncoder>(map->graph, ParseObservationMode(mode),
                                                         max_drones, vanish_at_goal);
           }),
           py::arg("map"), py::arg("observation") = "features", py::arg("max_drones") = 3,
           py::arg("vanish_at_goal") = true)
      .def_property_readonly("size", &ObservationEncoder::size)
      .def(
          "encode",
          [](const ObservationEncoder& e, const std::shared_ptr<PyMap>& map,
             const py::array_t<int32_t, py::array::c_style | py::array::forcecast>& states,
             int step) {
            const std::vector<DroneState> drones = StatesFromArray(*map, states);
            const py::ssize_t n = static_cast<py::ssize_t>(drones.size());
            py::array_t<float> obs({n, static_cast<py::ssize_t>(e.size())});
            py::array_t<int8_t> mask({n, static_cast<py::ssize_t>(map->graph->NumNodes())});
            for (py::ssize_t d = 0; d < n; ++d) {
              e.Write(drones, static_cast<DroneId>(d), step, obs.mutable_data(d, 0));
              e.WriteMask(drones[d], reinterpret_cast<uint8_t*>(mask.mutable_data(d, 0)));
            }
            return py::make_tuple(obs, mask);
          },
          py::arg("map"), py::arg("states"), py::arg("step") = 0,
          "(observations [drones, size], masks [drones, |V|]) for drone states [drones, 7]: "
          "node, next (-1 at a node), progress, edge_steps, goal, status (0 active, 1 arrived, "
          "2 crashed), start");

  py::class_<World>(m, "World")
      .def_property_readonly("step", &World::step)
      .def_property_readonly("done", &World::done)
      .def_property_readonly("terminated", &World::terminated)
      .def_property_readonly("truncated", &World::truncated)
      .def_property_readonly("team_cost", &World::team_cost)
      .def_property_readonly("arrived", &World::arrived)
      .def_property_readonly("total_collisions", &World::total_collisions)
      .def_property_readonly("num_drones", &World::NumDrones)
      .def_property_readonly("max_steps", [](const World& w) { return w.config().max_steps; })
      .def_property_readonly("starts", [](const World& w) { return w.task().starts; })
      .def_property_readonly("goals", [](const World& w) { return w.task().goals; })
      .def(
          "states", [](const World& w) { return StatesToArray(w.drones()); },
          "drone states [drones, 7]: node, next, progress, edge_steps, goal, status, start");

  py::class_<ParallelCore>(m, "ParallelCore")
      .def(py::init<std::shared_ptr<PyMap>, int, int64_t, bool, const std::string&,
                    const std::string&, uint64_t>(),
           py::arg("map"), py::arg("num_drones"), py::arg("max_steps") = 0,
           py::arg("vanish_at_goal") = true, py::arg("on_collision") = "end_episode",
           py::arg("observation") = "features", py::arg("seed") = 1)
      .def("reset", &ParallelCore::Reset, py::arg("seed") = py::none())
      .def("step", &ParallelCore::Step, py::arg("actions"))
      .def_property_readonly("agents", &ParallelCore::Agents)
      .def_property_readonly("possible_agents", &ParallelCore::PossibleAgents)
      .def_property_readonly("obs_size", &ParallelCore::obs_size)
      .def_property_readonly("seed", &ParallelCore::seed)
      .def_property_readonly("episode", &ParallelCore::episode)
      .def_property_readonly("map", &ParallelCore::map)
      .def_property_readonly("team_reward",
                             [](const ParallelCore& c) { return c.last().team_reward; })
      .def_property_readonly("world", &ParallelCore::world,
                             py::return_value_policy::reference_internal);

  py::class_<PyVectorEnv>(m, "VectorCore")
      .def(py::init([](const std::vector<std::shared_ptr<PyMap>>& maps,
                       const std::vector<int>& drones, int64_t max_steps, bool vanish_at_goal,
                       const std::string& on_collision, const std::string& observation,
                       uint64_t seed, int num_threads, int batch_size, int spin_us,
                       const std::string& mode, int64_t horizon, double order_rate,
                       const std::vector<std::tuple<int64_t, int64_t, int64_t, int64_t>>& orders,
                       const std::string& orders_file, const std::vector<int64_t>& depots,
                       int64_t deadline_steps, const std::string& assigner) {
             LifelongArgs a;
             a.mode = mode;
             a.horizon = horizon;
             a.order_rate = order_rate;
             a.orders = orders;
             a.orders_file = orders_file;
             a.depots = depots;
             a.deadline_steps = deadline_steps;
             a.assigner = assigner;
             return std::make_unique<PyVectorEnv>(maps, drones, max_steps, vanish_at_goal,
                                                  on_collision, observation, seed, num_threads,
                                                  batch_size, spin_us, a);
           }),
           py::arg("maps"), py::arg("drones"), py::arg("max_steps") = 0,
           py::arg("vanish_at_goal") = true, py::arg("on_collision") = "end_episode",
           py::arg("observation") = "features", py::arg("seed") = 1, py::arg("num_threads") = 1,
           py::arg("batch_size") = 0, py::arg("spin_us") = 200, py::arg("mode") = "oneshot",
           py::arg("horizon") = 1000, py::arg("order_rate") = 50.0,
           py::arg("orders") = std::vector<std::tuple<int64_t, int64_t, int64_t, int64_t>>{},
           py::arg("orders_file") = "", py::arg("depots") = std::vector<int64_t>{},
           py::arg("deadline_steps") = 0, py::arg("assigner") = "nearest")
      .def("reset", &PyVectorEnv::Reset, py::arg("seed") = py::none())
      .def("step", &PyVectorEnv::Step, py::arg("actions"))
      .def("send", &PyVectorEnv::Send, py::arg("actions"), py::arg("env_ids") = py::none())
      .def("recv", &PyVectorEnv::Recv)
      .def_property_readonly("num_envs", &PyVectorEnv::num_envs)
      .def_property_readonly("max_drones", &PyVectorEnv::max_drones)
      .def_property_readonly("max_nodes", &PyVectorEnv::max_nodes)
      .def_property_readonly("obs_size", &PyVectorEnv::obs_size)
      .def_property_readonly("batch_size", &PyVectorEnv::batch_size)
      .def_property_readonly("num_threads", &PyVectorEnv::num_threads)
      .def("world", &PyVectorEnv::world, py::arg("env"),
           py::return_value_policy::reference_internal)
      .def("map", &PyVectorEnv::map, py::arg("env"))
      .def_property_readonly("lifelong", &PyVectorEnv::lifelong)
      .def("lifelong_stats", &PyVectorEnv::LifelongStats, py::arg("env") = py::none())
      .def("order_events", &PyVectorEnv::OrderEvents, py::arg("env") = py::none())
      .def("orders", &PyVectorEnv::Orders, py::arg("env") = py::none());

  BindDrp(m);
  BindDrpVector(m);
}
