// skylane._core.DrpVectorCore: common/env/drp_vector_env.h for Python. It only converts: int32
// actions in, fresh numpy arrays out; stepping runs with the GIL released.
#include "drp_vector_env.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "common/drp/drp_map.h"
#include "common/env/drp_vector_env.h"

namespace py = pybind11;

namespace skylane {
namespace {

using Ids = py::array_t<int32_t, py::array::c_style | py::array::forcecast>;

// Copies of the rows of `ids` (every world when empty), as Out (bool for 0/1 bytes).
template <typename Out = void, typename T>
py::array Rows(const std::vector<T>& src, const std::vector<int32_t>& ids, int n_envs,
               std::vector<py::ssize_t> inner) {
  using O = std::conditional_t<std::is_void_v<Out>, T, Out>;
  static_assert(sizeof(O) == sizeof(T));
  size_t width = 1;
  for (py::ssize_t s : inner) width *= static_cast<size_t>(s);
  const size_t rows = ids.empty() ? static_cast<size_t>(n_envs) : ids.size();
  std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(rows)};
  shape.insert(shape.end(), inner.begin(), inner.end());
  py::array_t<O> out(shape);
  char* dst = reinterpret_cast<char*>(out.mutable_data());
  if (ids.empty()) {
    std::memcpy(dst, src.data(), src.size() * sizeof(T));
  } else {
    for (size_t r = 0; r < ids.size(); ++r) {
      std::memcpy(dst + r * width * sizeof(T), src.data() + static_cast<size_t>(ids[r]) * width,
                  width * sizeof(T));
    }
  }
  return out;
}

class DrpVectorCore {
 public:
  DrpVectorCore(const std::string& map_dir, const std::string& map_name, int num_envs, int drones,
                double speed, const std::string& collision, int time_limit, double goal,
                double coll, double wait, double move,
                const std::vector<std::vector<NodeId>>& starts,
                const std::vector<std::vector<NodeId>>& goals, uint32_t seed,
                const std::vector<std::vector<NodeId>>& avail_order, int num_threads,
                int batch_size, int spin_us, double parallel_min_us) {
    Map map = LoadDrpMap(map_dir, map_name, speed);
    DrpVectorEnvConfig c;
    c.num_envs = num_envs;
    c.num_drones = drones;
    c.drp.speed = speed;
    c.drp.collision = ParseDrpCollision(collision);
    c.drp.time_limit = time_limit;
    c.drp.rewards = DrpRewards{goal, coll, wait, move};
    c.starts = starts;
    c.goals = goals;
    c.seed = seed;
    c.avail_order = avail_order;
    c.num_threads = num_threads;
    c.batch_size = batch_size;
    c.spin_us = spin_us;
    c.parallel_min_us = parallel_min_us;
    env_ = std::make_unique<DrpVectorEnv>(map.graph, std::move(c));
  }

  py::tuple Reset(std::optional<uint32_t> seed) {
    {
      py::gil_scoped_release release;
      env_->Reset(seed);
    }
    py::tuple t = Output({});
    return py::make_tuple(t[0], t[3]);
  }

  py::tuple Step(const py::object& action_obj) {
    const Ids actions = ReadActions(action_obj, env_->num_envs(), "step");
    const int32_t* a = actions.data();
    {
      py::gil_scoped_release release;
      env_->Step(a);
    }
    return Output({});
  }

  void Send(const py::object& action_obj, const py::object& env_ids) {
    std::vector<int32_t> ids;
    if (!env_ids.is_none()) {
      const Ids e = Ids::ensure(env_ids);
      if (!e || e.ndim() != 1) {
        throw std::invalid_argument("DrpVectorEnv.send: env_ids must be a 1-D integer array");
      }
      ids.assign(e.data(), e.data() + e.shape(0));
    } else {
      for (int i = 0; i < env_->num_envs(); ++i) ids.push_back(i);
    }
    const Ids actions = ReadActions(action_obj, static_cast<int>(ids.size()), "send");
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
  int num_drones() const { return env_->num_drones(); }
  int num_nodes() const { return env_->num_nodes(); }
  int obs_size() const { return env_->obs_size(); }
  int max_legal() const { return env_->max_legal(); }
  int batch_size() const { return env_->batch_size(); }
  int num_threads() const { return env_->num_threads(); }
  int in_flight() const { return env_->in_flight(); }

 private:
  Ids ReadActions(const py::object& obj, int rows, const char* what) const {
    Ids a = Ids::ensure(obj);
    if (!a || a.ndim() != 2 || a.shape(0) != rows || a.shape(1) != env_->num_drones()) {
      throw std::invalid_argument(
          std::string("DrpVectorEnv.") + what + ": actions must be an integer array of shape (" +
          std::to_string(rows) + ", " + std::to_string(env_->num_drones()) + ")");
    }
    return a;
  }

  // (obs, rewards, dones, infos) of the worlds `ids` (all when empty).
  py::tuple Output(const std::vector<int32_t>& ids) const {
    const DrpVectorRows& r = env_->rows();
    const int n = env_->num_envs();
    const py::ssize_t d = env_->num_drones();
    py::dict info;
    info["avail_actions"] = Rows<bool>(r.mask, ids, n, {d, env_->num_nodes()});
    info["legal_actions"] = Rows(r.legal, ids, n, {d, env_->max_legal()});
    info["num_legal"] = Rows(r.num_legal, ids, n, {d});
    info["goal"] = Rows<bool>(r.goal, ids, n, {});
    info["collision"] = Rows<bool>(r.collision, ids, n, {});
    info["timeup"] = Rows<bool>(r.timeup, ids, n, {});
    info["distance_from_start"] = Rows(r.distance, ids, n, {d});
    info["step"] = Rows(r.step, ids, n, {});
    info["wait"] = Rows(r.wait, ids, n, {d});
    info["done"] = Rows<bool>(r.done, ids, n, {});
    info["first"] = Rows<bool>(r.first, ids, n, {});
    info["episode"] = Rows(r.episode, ids, n, {});
    info["outcome"] = Rows(r.outcome, ids, n, {});
    info["starts"] = Rows(r.starts, ids, n, {d});
    info["goals"] = Rows(r.goals, ids, n, {d});
    if (ids.empty()) {
      py::array_t<int32_t> all(n);
      for (int i = 0; i < n; ++i) all.mutable_data()[i] = i;
      info["env_id"] = all;
    } else {
      info["env_id"] = py::array_t<int32_t>(static_cast<py::ssize_t>(ids.size()), ids.data());
    }
    return py::make_tuple(Rows(r.obs, ids, n, {d, env_->obs_size()}), Rows(r.reward, ids, n, {d}),
                          Rows<bool>(r.drone_done, ids, n, {d}), info);
  }

  std::unique_ptr<DrpVectorEnv> env_;
};

}  // namespace

void BindDrpVector(py::module_& m) {
  py::class_<DrpVectorCore>(m, "DrpVectorCore")
      .def(py::init<const std::string&, const std::string&, int, int, double, const std::string&,
                    int, double, double, double, double, const std::vector<std::vector<NodeId>>&,
                    const std::vector<std::vector<NodeId>>&, uint32_t,
                    const std::vector<std::vector<NodeId>>&, int, int, int, double>(),
           py::arg("map_dir"), py::arg("map_name"), py::arg("num_envs"), py::arg("drones"),
           py::arg("speed"), py::arg("collision"), py::arg("time_limit"), py::arg("goal"),
           py::arg("collision_reward"), py::arg("wait"), py::arg("move"), py::arg("starts"),
           py::arg("goals"), py::arg("seed"), py::arg("avail_order"), py::arg("num_threads"),
           py::arg("batch_size"), py::arg("spin_us"), py::arg("parallel_min_us"))
      .def("reset", &DrpVectorCore::Reset, py::arg("seed") = py::none())
      .def("step", &DrpVectorCore::Step, py::arg("actions"))
      .def("send", &DrpVectorCore::Send, py::arg("actions"), py::arg("env_ids") = py::none())
      .def("recv", &DrpVectorCore::Recv)
      .def_property_readonly("num_envs", &DrpVectorCore::num_envs)
      .def_property_readonly("num_drones", &DrpVectorCore::num_drones)
      .def_property_readonly("num_nodes", &DrpVectorCore::num_nodes)
      .def_property_readonly("obs_size", &DrpVectorCore::obs_size)
      .def_property_readonly("max_legal", &DrpVectorCore::max_legal)
      .def_property_readonly("batch_size", &DrpVectorCore::batch_size)
      .def_property_readonly("num_threads", &DrpVectorCore::num_threads)
      .def_property_readonly("in_flight", &DrpVectorCore::in_flight);
}

}  // namespace skylane
