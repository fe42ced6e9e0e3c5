// skylane._core.DrpCore: the C++ DRP episode (common/drp/drp_episode.h) with the reference
// drp_env's step() results built directly as Python objects. The rules are all in the core; this
// file only converts: actions in, (obs, rewards, dones, info) out, the episode log, get_pos_list.
#include "drp_env.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "common/drp/drp_episode.h"
#include "common/drp/drp_map.h"

namespace py = pybind11;

namespace skylane {
namespace {

// Python's truth for a new reference (Py_True / Py_False).
py::object Bool(bool b) { return py::reinterpret_borrow<py::object>(b ? Py_True : Py_False); }

class DrpCore {
 public:
  DrpCore(const std::string& map_dir, const std::string& map_name, double speed,
          const std::string& collision, int time_limit, double goal, double coll, double wait,
          double move, int int_rewards)
      : int_rewards_(int_rewards) {
    Map map = LoadDrpMap(map_dir, map_name, speed);
    graph_ = map.graph;
    DrpConfig c;
    c.speed = speed;
    c.collision = ParseDrpCollision(collision);
    c.time_limit = time_limit;
    c.rewards = DrpRewards{goal, coll, wait, move};
    episode_ = std::make_unique<DrpEpisode>(graph_, c);
    const int nv = graph_->NumNodes();
    avail_lists_.resize(nv);
    avail_onehots_.resize(nv);
    for (NodeId v = 0; v < nv; ++v) {
      std::vector<NodeId> out;  // until set_avail_order: the core's own order
      out.push_back(v);
      for (const Neighbor& nb : graph_->Neighbors(v)) out.push_back(nb.node);
      SetAvail(v, out);
    }
    for (const char* k : {"goal", "collision", "timeup", "distance_from_start", "step", "wait"}) {
      keys_.push_back(py::str(k));
    }
    key_result_ = py::str("result");
    key_time_ = py::str("termination_time");
    key_type_ = py::str("type");
    key_pos_ = py::str("pos");
    key_cgoal_ = py::str("current_goal");
    key_cstart_ = py::str("current_start");
    key_obs_ = py::str("obs");
  }

  int num_nodes() const { return graph_->NumNodes(); }
  int num_drones() const { return episode_->NumDrones(); }

  std::vector<std::pair<double, double>> NodeXy() const {
    std::vector<std::pair<double, double>> out;
    for (NodeId v = 0; v < graph_->NumNodes(); ++v) {
      out.emplace_back(graph_->node(v).x, graph_->node(v).y);
    }
    return out;
  }
  // The edges (u, v) in the order of edge.csv.
  std::vector<std::pair<int, int>> Edges() const {
    std::vector<std::pair<int, int>> out;
    for (EdgeId e = 0; e < graph_->NumEdges(); ++e) {
      out.emplace_back(graph_->edge(e).u, graph_->edge(e).v);
    }
    return out;
  }

  // The order in which get_avail_agent_actions lists a node's actions (the reference's).
  void SetAvailOrder(const std::vector<std::vector<NodeId>>& order) {
    if (static_cast<int>(order.size()) != graph_->NumNodes()) {
      throw std::invalid_argument("set_avail_order: one list per node expected");
    }
    for (NodeId v = 0; v < graph_->NumNodes(); ++v) SetAvail(v, order[v]);
  }

  py::array_t<double> Reset(const std::vector<NodeId>& starts, const std::vector<NodeId>& goals) {
    episode_->Reset(starts, goals);
    const int n = episode_->NumDrones();
    // Fresh arrays per episode, updated in place by every step (as the reference's are).
    wait_ = py::array_t<double>(n);
    distance_ = py::array_t<double>(n);
    std::memset(wait_.mutable_data(), 0, sizeof(double) * n);
    std::memset(distance_.mutable_data(), 0, sizeof(double) * n);
    actions_.assign(n, kNoNode);
    ++episode_count_;
    return Observations();
  }

  py::tuple Step(py::handle actions) {
    if (!wait_) throw std::logic_error("DrpEnv.step called before reset()");
    if (episode_->done()) {
      throw std::logic_error("DrpEnv.step called after the episode ended; call reset()");
    }
    const int n = episode_->NumDrones();
    ReadActions(actions, n);
    episode_->Step(actions_.data());
    const auto& drones = episode_->drones();
    double* w = wait_.mutable_data();
    double* dist = distance_.mutable_data();
    py::list rewards(n);
    py::list dones(n);
    for (int i = 0; i < n; ++i) {
      const DrpDrone& d = drones[i];
      w[i] = d.wait;
      dist[i] = d.distance;
      const double r = episode_->rewards()[i];
      rewards[i] = IntReward(episode_->reward_kinds()[i])
                       ? py::reinterpret_steal<py::object>(PyLong_FromDouble(r))
                       : py::reinterpret_steal<py::object>(PyFloat_FromDouble(r));
      dones[i] = Bool(d.done);
    }
    py::dict info;
    info[keys_[0]] = Bool(episode_->goal());
    info[keys_[1]] = Bool(episode_->collided());
    info[keys_[2]] = Bool(episode_->timeup());
    info[keys_[3]] = distance_;
    info[keys_[4]] = py::int_(episode_->step());
    info[keys_[5]] = wait_;
    if (episode_->done()) {
      // The reference's log entry (the core decides its result from this last step).
      py::dict entry;
      entry[key_result_] = py::str(ToString(episode_->outcome()));
      entry[key_time_] = py::int_(episode_->step());
      entry[keys_[3]] = distance_;
      log_[py::int_(episode_count_)] = entry;
    }
    return py::make_tuple(Observations(), rewards, dones, info);
  }

  // (onehot, list) of drone i's available actions, as get_avail_agent_actions returns them.
  py::tuple Avail(int i, int n_actions) const {
    CheckDrone(i);
    const DrpDrone& d = episode_->drones()[i];
    NodeId single = kNoNode;
    if (episode_->Pinned(i)) {
      single = d.goal;
    } else if (d.at == kNoNode) {
      single = d.current_goal;
    }
    if (single == kNoNode && d.at != kNoNode && n_actions == graph_->NumNodes()) {
      const py::array_t<double>& t = avail_onehots_[d.at];
      py::array_t<double> onehot(n_actions);
      std::memcpy(onehot.mutable_data(), t.data(), sizeof(double) * n_actions);
      return py::make_tuple(onehot, py::reinterpret_steal<py::object>(PyList_GetSlice(
                                        avail_lists_[d.at].ptr(), 0, PY_SSIZE_T_MAX)));
    }
    py::list list;
    if (single != kNoNode) {
      list.append(single);
    } else if (d.at == kNoNode) {
      list.append(py::none());  // the reference's [current_goal] while that is None (not reached)
    } else {
      list = py::reinterpret_steal<py::list>(
          PyList_GetSlice(avail_lists_[d.at].ptr(), 0, PY_SSIZE_T_MAX));
    }
    py::array_t<double> onehot(n_actions);
    double* o = onehot.mutable_data();
    std::memset(o, 0, sizeof(double) * n_actions);
    for (py::handle a : list) {
      const int v = a.cast<int>();
      if (v >= 0 && v < n_actions) o[v] = 1.0;
    }
    return py::make_tuple(onehot, list);
  }

  py::array_t<double> Observations() const {
    const int n = episode_->NumDrones();
    const int width = 2 * graph_->NumNodes();
    py::array_t<double> obs({n, width});
    double* out = obs.mutable_data();
    for (int i = 0; i < n; ++i) {
      episode_->Observation(i, &buf_);
      std::memcpy(out + static_cast<size_t>(i) * width, buf_.data(), sizeof(double) * width);
    }
    return obs;
  }

  // get_pos_list(): per drone {"type": "n", "pos": node} or {"type": "e", "pos": (a, b),
  // "current_goal", "current_start", "obs": the position half of its observation}.
  py::list PosList() const {
    py::list out;
    const int nv = graph_->NumNodes();
    for (int i = 0; i < episode_->NumDrones(); ++i) {
      const DrpPlace p = episode_->Place(i);
      py::dict e;
      if (!p.on_edge) {
        e[key_type_] = py::str("n");
        e[key_pos_] = py::int_(p.node);
      } else {
        py::array_t<double> half(nv);
        double* h = half.mutable_data();
        std::memset(h, 0, sizeof(double) * nv);
        NodeId node[2];
        double value[2];
        const int k = episode_->PositionEntries(i, node, value);
        py::tuple pos(k);
        for (int s = 0; s < k; ++s) {
          h[node[s]] = value[s];
          pos[s] = py::int_(node[s]);
        }
        e[key_type_] = py::str("e");
        e[key_pos_] = pos;
        e[key_cgoal_] = p.current_goal == kNoNode ? py::object(py::none())
                                                  : py::object(py::int_(p.current_goal));
        e[key_cstart_] = py::int_(p.current_start);
        e[key_obs_] = half;
      }
      out.append(e);
    }
    return out;
  }

  // Per drone (x, y, at or -1, current_start, current_goal or -1, goal, reached, done).
  py::list States() const {
    py::list out;
    for (const DrpDrone& d : episode_->drones()) {
      out.append(
          py::make_tuple(d.x, d.y, d.at, d.start, d.current_goal, d.goal, d.reached, d.done));
    }
    return out;
  }

  const py::dict& log() const { return log_; }
  int step() const { return episode_->step(); }
  bool done() const { return episode_->done(); }

 private:
  void CheckDrone(int i) const {
    if (i < 0 || i >= episode_->NumDrones()) {
      throw py::index_error("drone " + std::to_string(i) + " outside 0.." +
                            std::to_string(episode_->NumDrones() - 1));
    }
  }

  void SetAvail(NodeId v, const std::vector<NodeId>& order) {
    const int nv = graph_->NumNodes();
    py::list list;
    py::array_t<double> onehot(nv);
    double* o = onehot.mutable_data();
    std::memset(o, 0, sizeof(double) * nv);
    for (NodeId a : order) {
      if (a < 0 || a >= nv) throw std::invalid_argument("set_avail_order: not a node");
      list.append(a);
      o[a] = 1.0;
    }
    avail_lists_[v] = list;
    avail_onehots_[v] = onehot;
  }

  // One action per drone; anything that is not a node id (None, 2.5, -1, a string) waits, as
  // an unavailable action does in the reference. Fewer actions than drones is an IndexError.
  void ReadActions(py::handle actions, int n) {
    PyObject* seq = actions.ptr();
    const int nv = graph_->NumNodes();
    if (PyList_Check(seq) || PyTuple_Check(seq)) {
      if (PySequence_Fast_GET_SIZE(seq) < n) TooFew(PySequence_Fast_GET_SIZE(seq), n);
      PyObject** items = PySequence_Fast_ITEMS(seq);
      for (int i = 0; i < n; ++i) actions_[i] = ToNode(items[i], nv);
    } else {
      const py::sequence s = py::reinterpret_borrow<py::sequence>(actions);
      if (static_cast<int>(py::len(s)) < n) TooFew(py::len(s), n);
      for (int i = 0; i < n; ++i) actions_[i] = ToNode(s[i].ptr(), nv);
    }
  }

  [[noreturn]] static void TooFew(size_t got, int n) {
    throw py::index_error("step: " + std::to_string(got) + " actions for " + std::to_string(n) +
                          " drones");
  }

  static NodeId ToNode(PyObject* o, int nv) {
    long v = -1;
    if (PyLong_Check(o)) {
      int overflow = 0;
      v = PyLong_AsLongAndOverflow(o, &overflow);
      if (overflow != 0) return kNoNode;
    } else if (PyObject* index = PyNumber_Index(o)) {  // numpy integers
      int overflow = 0;
      v = PyLong_AsLongAndOverflow(index, &overflow);
      Py_DECREF(index);
      if (overflow != 0) return kNoNode;
    } else {
      PyErr_Clear();
      const double x = PyFloat_AsDouble(o);  // 3.0 == 3 in the reference's `in` test
      if (PyErr_Occurred()) {
        PyErr_Clear();
        return kNoNode;
      }
      if (!(x >= 0 && x < nv) || x != std::floor(x)) return kNoNode;
      v = static_cast<long>(x);
    }
    return v >= 0 && v < nv ? static_cast<NodeId>(v) : kNoNode;
  }

  std::shared_ptr<const Graph> graph_;
  std::unique_ptr<DrpEpisode> episode_;
  // Bit k set: rewards of DrpRewardKind k are Python ints (their reference expression is an
  // int: r_goal, the literal 0, r_coll * speed, r_wait * speed, r_move * speed).
  int int_rewards_ = ~0;
  bool IntReward(DrpRewardKind kind) const { return (int_rewards_ >> static_cast<int>(kind)) & 1; }
  std::vector<py::list> avail_lists_;
  std::vector<py::array_t<double>> avail_onehots_;
  std::vector<py::str> keys_;
  py::str key_result_, key_time_, key_type_, key_pos_, key_cgoal_, key_cstart_, key_obs_;
  py::array_t<double> wait_, distance_;
  py::dict log_;
  int episode_count_ = 0;
  std::vector<NodeId> actions_;
  mutable std::vector<double> buf_;
};

}  // namespace

void BindDrp(py::module_& m) {
  m.def(
      "drp_maps_dir", [] { return std::string(SKYLANE_MAPS_DIR) + "/drp"; },
      "the source tree's maps/drp folder (map_NAME/{node,edge}.csv)");
  py::class_<DrpCore>(m, "DrpCore")
      .def(py::init<const std::string&, const std::string&, double, const std::string&, int, double,
                    double, double, double, int>(),
           py::arg("map_dir"), py::arg("map_name"), py::arg("speed"), py::arg("collision"),
           py::arg("time_limit"), py::arg("goal"), py::arg("collision_reward"), py::arg("wait"),
           py::arg("move"), py::arg("int_rewards"))
      .def_property_readonly("num_nodes", &DrpCore::num_nodes)
      .def_property_readonly("num_drones", &DrpCore::num_drones)
      .def_property_readonly("node_xy", &DrpCore::NodeXy)
      .def_property_readonly("edges", &DrpCore::Edges)
      .def_property_readonly("step_count", &DrpCore::step)
      .def_property_readonly("done", &DrpCore::done)
      .def_property_readonly("log", &DrpCore::log)
      .def("set_avail_order", &DrpCore::SetAvailOrder, py::arg("order"))
      .def("reset", &DrpCore::Reset, py::arg("starts"), py::arg("goals"))
      .def("step", &DrpCore::Step, py::arg("joint_action"))
      .def("avail", &DrpCore::Avail, py::arg("agent_id"), py::arg("n_actions"))
      .def("observations", &DrpCore::Observations)
      .def("pos_list", &DrpCore::PosList)
      .def("states", &DrpCore::States);
}

}  // namespace skylane
