#include "common/drp/drp_subset_bound.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>
#include <tuple>

#include "common/core/cpu_clock.h"

namespace skylane {

double DrpFractionalPacking(int drones, const std::vector<std::vector<int>>& sets,
                            const std::vector<double>& values, std::vector<double>* weights) {
  const int m = drones;
  const int nv = static_cast<int>(sets.size());
  if (values.size() != sets.size()) {
    throw std::invalid_argument("DrpFractionalPacking: " + std::to_string(sets.size()) +
                                " sets but " + std::to_string(values.size()) + " values");
  }
  weights->assign(nv, 0.0);
  if (nv == 0 || m == 0) return 0;
  // Tableau of max c.x, A x <= 1, x >= 0 with the slacks as the first basis; Bland's rule.
  const int cols = nv + m;
  std::vector<std::vector<double>> a(m, std::vector<double>(cols + 1, 0.0));
  for (int j = 0; j < nv; ++j) {
    for (int i : sets[j]) {
      if (i < 0 || i >= m) {
        throw std::invalid_argument("DrpFractionalPacking: set " + std::to_string(j) +
                                    " names drone " + std::to_string(i));
      }
      a[i][j] = 1.0;
    }
  }
  for (int i = 0; i < m; ++i) {
    a[i][nv + i] = 1.0;
    a[i][cols] = 1.0;
  }
  std::vector<double> z(cols + 1, 0.0);  // reduced costs (c_j - z_j), z[cols] = -objective
  for (int j = 0; j < nv; ++j) z[j] = values[j];
  std::vector<int> basis(m);
  std::iota(basis.begin(), basis.end(), nv);
  constexpr double kEps = 1e-9;
  for (int iteration = 0; iteration < 100000; ++iteration) {
    int enter = -1;
    for (int j = 0; j < cols; ++j) {
      if (z[j] > kEps) {
        enter = j;
        break;
      }
    }
    if (enter < 0) break;
    int leave = -1;
    double best = 0;
    for (int i = 0; i < m; ++i) {
      if (a[i][enter] <= kEps) continue;
      const double ratio = a[i][cols] / a[i][enter];
      if (leave < 0 || ratio < best - kEps || (ratio <= best + kEps && basis[i] < basis[leave])) {
        leave = i;
        best = ratio;
      }
    }
    if (leave < 0) break;  // unbounded: impossible with every column covering a row
    const double pivot = a[leave][enter];
    for (double& v : a[leave]) v /= pivot;
    for (int i = 0; i < m; ++i) {
      if (i == leave || a[i][enter] == 0) continue;
      const double f = a[i][enter];
      for (int j = 0; j <= cols; ++j) a[i][j] -= f * a[leave][j];
    }
    const double f = z[enter];
    for (int j = 0; j <= cols; ++j) z[j] -= f * a[leave][j];
    basis[leave] = enter;
  }
  for (int i = 0; i < m; ++i) {
    if (basis[i] < nv) (*weights)[basis[i]] = std::max(0.0, a[i][cols]);
  }
  // Feasible in floating point: scale down until no drone is covered more than once.
  double cover_max = 0;
  std::vector<double> cover(m, 0.0);
  for (int j = 0; j < nv; ++j) {
    for (int i : sets[j]) cover[i] += (*weights)[j];
  }
  for (double c : cover) cover_max = std::max(cover_max, c);
  const double scale = cover_max > 1 ? 1 / cover_max : 1.0;
  double value = 0;
  for (int j = 0; j < nv; ++j) {
    (*weights)[j] *= scale * (1 - 1e-12);
    value += (*weights)[j] * values[j];
  }
  return value;
}

DrpSubsetBound ComputeDrpSubsetBound(const DrpGroupSearch& search,
                                     const std::vector<NodeId>& starts,
                                     const std::vector<NodeId>& goals,
                                     const DrpSubsetBoundOptions& options) {
  const int n = static_cast<int>(starts.size());
  if (goals.size() != starts.size()) {
    throw std::invalid_argument("ComputeDrpSubsetBound: " + std::to_string(starts.size()) +
                                " starts but " + std::to_string(goals.size()) + " goals");
  }
  if (options.max_group < 2 || options.max_group > 4) {
    throw std::invalid_argument("ComputeDrpSubsetBound: max_group " +
                                std::to_string(options.max_group) + " (2 to 4)");
  }
  const int horizon = options.time_limit;
  const DrpFlights& flights = search.places().flights();
  const double cpu0 = ThreadCpuMs();
  auto out_of_time = [&] {
    return options.cpu_seconds > 0 && ThreadCpuMs() - cpu0 > 1e3 * options.cpu_seconds;
  };
  DrpSubsetBound out;
  std::vector<int> alone(n);
  for (int i = 0; i < n; ++i) {
    const int s = starts[i] == goals[i] ? horizon : flights.Steps(starts[i], goals[i]);
    alone[i] = s < 0 ? horizon : std::min(s, horizon);
    out.alone += alone[i];
  }
  std::map<std::vector<int>, int> excess;  // every subset solved
  auto solve = [&](const std::vector<int>& drones) {
    std::vector<NodeId> s, g;
    int fewest = 0;
    for (int i : drones) {
      s.push_back(starts[i]);
      g.push_back(goals[i]);
      fewest += alone[i];
    }
    DrpGroupOptions o;
    o.time_limit = horizon;
    o.max_labels = options.max_labels;
    if (options.cpu_seconds > 0) {
      o.cpu_seconds = std::max(1e-3, options.cpu_seconds - 1e-3 * (ThreadCpuMs() - cpu0));
    }
    const DrpGroupResult r = search.Solve(s, g, o);
    // A subset with no valid plan at all makes the whole problem infeasible; its excess is then
    // capped at every drone never arriving, which is still a valid bound on any valid plan.
    const int capped = std::min<int64_t>(
        r.lower_bound, static_cast<int64_t>(horizon) * static_cast<int>(drones.size()));
    DrpSubset sub{drones, std::max(0, capped - fewest), r.proven};
    excess[drones] = sub.excess;
    out.subsets.push_back(std::move(sub));
  };
  for (int a = 0; a < n && !out_of_time(); ++a) {
    for (int b = a + 1; b < n; ++b) solve({a, b});
  }
  auto pair_excess = [&](int a, int b) {
    auto it = excess.find({std::min(a, b), std::max(a, b)});
    return it == excess.end() ? 0 : it->second;
  };
  if (options.max_group >= 3) {
    for (int a = 0; a < n && !out_of_time(); ++a) {
      for (int b = a + 1; b < n && !out_of_time(); ++b) {
        for (int c = b + 1; c < n; ++c) solve({a, b, c});
      }
    }
  }
  if (options.max_group >= 4 && options.max_quadruples > 0) {
    // Candidates: four drones linked by subsets with an excess; the largest sum of the excesses
    // of the pairs and triples inside first.
    std::vector<std::pair<int, std::vector<int>>> quads;
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        for (int c = b + 1; c < n; ++c) {
          for (int d = c + 1; d < n; ++d) {
            const std::vector<int> q = {a, b, c, d};
            int sum = 0;
            std::vector<int> root = {0, 1, 2, 3};
            auto find = [&](int x) {
              while (root[x] != x) x = root[x];
              return x;
            };
            for (int x = 0; x < 4; ++x) {
              for (int y = x + 1; y < 4; ++y) {
                const int e = pair_excess(q[x], q[y]);
                sum += e;
                if (e > 0) root[find(x)] = find(y);
              }
            }
            for (int skip = 0; skip < 4; ++skip) {
              std::vector<int> t;
              for (int x = 0; x < 4; ++x) {
                if (x != skip) t.push_back(q[x]);
              }
              auto it = excess.find(t);
              const int e = it == excess.end() ? 0 : it->second;
              sum += e;
              if (e > 0) {
                const int first = skip == 0 ? 1 : 0;
                for (int x = 0; x < 4; ++x) {
                  if (x != skip) root[find(x)] = find(first);
                }
              }
            }
            bool linked = true;
            for (int x = 1; x < 4; ++x) linked = linked && find(x) == find(0);
            if (linked && sum > 0) quads.emplace_back(-sum, q);
          }
        }
      }
    }
    std::sort(quads.begin(), quads.end());
    for (size_t k = 0; k < quads.size() && static_cast<int>(k) < options.max_quadruples; ++k) {
      if (out_of_time()) break;
      solve(quads[k].second);
    }
  }
  std::vector<std::vector<int>> sets;
  std::vector<double> values;
  for (const DrpSubset& s : out.subsets) {
    if (s.excess <= 0) continue;
    sets.push_back(s.drones);
    values.push_back(s.excess);
  }
  std::vector<double> weights;
  out.packing = DrpFractionalPacking(n, sets, values, &weights);
  out.bound = out.alone + static_cast<int>(std::ceil(out.packing - 1e-6));
  return out;
}

}  // namespace skylane
