#include "common/replay/replay_svg.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace skylane {

namespace {

constexpr const char* kPalette[] = {"#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4",
                                    "#42d4f4", "#f032e6", "#9a6324", "#469990", "#800000",
                                    "#808000", "#000075", "#bfef45", "#fabed4", "#dcbeff"};

std::string Color(int i) {
  const int n = static_cast<int>(sizeof kPalette / sizeof kPalette[0]);
  if (i < n) return kPalette[i];
  char buf[32];
  std::snprintf(buf, sizeof buf, "hsl(%d,70%%,45%%)", (i * 137) % 360);
  return buf;
}

struct Frame {
  double min_x, max_x, min_y, max_y, scale, ox, oy;
  double X(double x) const { return ox + (x - min_x) * scale; }
  double Y(double y) const { return oy + (max_y - y) * scale; }  // y grows upward on maps
};

Frame Fit(const Graph& g, int width, int height, int margin) {
  Frame f{std::numeric_limits<double>::max(),
          std::numeric_limits<double>::lowest(),
          std::numeric_limits<double>::max(),
          std::numeric_limits<double>::lowest(),
          1,
          0,
          0};
  for (const Node& n : g.nodes()) {
    f.min_x = std::min(f.min_x, n.x);
    f.max_x = std::max(f.max_x, n.x);
    f.min_y = std::min(f.min_y, n.y);
    f.max_y = std::max(f.max_y, n.y);
  }
  const double w = std::max(f.max_x - f.min_x, 1e-9), h = std::max(f.max_y - f.min_y, 1e-9);
  f.scale = std::min((width - 2.0 * margin) / w, (height - 2.0 * margin - 30) / h);
  f.ox = margin + ((width - 2.0 * margin) - w * f.scale) / 2;
  f.oy = margin + 30 + ((height - 2.0 * margin - 30) - h * f.scale) / 2;
  return f;
}

// Where a drone is drawn: at its node, or part-way along its edge.
void Place(const Graph& g, const Frame& f, const DroneState& d, double* x, double* y) {
  const Node& a = g.node(d.pos.node);
  if (!d.pos.OnEdge() || d.pos.edge_steps <= 0) {
    *x = f.X(a.x);
    *y = f.Y(a.y);
    return;
  }
  const Node& b = g.node(d.pos.next);
  const double t = static_cast<double>(d.pos.progress) / d.pos.edge_steps;
  *x = f.X(a.x + t * (b.x - a.x));
  *y = f.Y(a.y + t * (b.y - a.y));
}

}  // namespace

std::string RenderEpisodeSvg(const Replay& replay, int episode, const SvgOptions& o) {
  if (episode < 0 || episode >= static_cast<int>(replay.episodes.size())) {
    throw std::invalid_argument("episode " + std::to_string(episode) + " is not in the replay (" +
                                std::to_string(replay.episodes.size()) + " recorded)");
  }
  const ReplayEpisode& ep = replay.episodes[episode];
  const Graph& g = *replay.header.graph;
  const Frame f = Fit(g, o.width, o.height, 24);
  const int n = ep.task.NumDrones();
  const int steps = static_cast<int>(ep.steps.size());
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << o.width << "\" height=\"" << o.height
    << "\" viewBox=\"0 0 " << o.width << " " << o.height
    << "\" font-family=\"DejaVu Sans, Arial, sans-serif\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"#fbfcfd\"/>\n";
  int collisions = 0;
  for (const ReplayStep& st : ep.steps) {
    for (const Event& e : st.events) {
      collisions += e.type == EventType::kVertexCollision || e.type == EventType::kEdgeCollision;
    }
  }
  s << "<text x=\"24\" y=\"26\" font-size=\"15\" font-weight=\"bold\">" << replay.header.map
    << " - " << replay.header.policy << " - episode " << ep.episode << ": " << n << " drones, "
    << steps << " steps, team cost " << ep.team_cost
    << (collisions ? ", " + std::to_string(collisions) + " collision(s)" : std::string())
    << (ep.truncated ? ", step limit" : "") << "</text>\n";
  // The map: edges with their length in steps, nodes with their ids.
  for (const Edge& e : g.edges()) {
    const Node& a = g.node(e.u);
    const Node& b = g.node(e.v);
    s << "<line x1=\"" << f.X(a.x) << "\" y1=\"" << f.Y(a.y) << "\" x2=\"" << f.X(b.x) << "\" y2=\""
      << f.Y(b.y) << "\" stroke=\"#b8c4d0\" stroke-width=\"3\"/>\n";
    if (o.label_steps) {
      s << "<text x=\"" << f.X((a.x + b.x) / 2) << "\" y=\"" << f.Y((a.y + b.y) / 2) - 3
        << "\" font-size=\"9\" fill=\"#789\" text-anchor=\"middle\">" << e.steps << "</text>\n";
    }
  }
  for (NodeId v = 0; v < g.NumNodes(); ++v) {
    s << "<circle cx=\"" << f.X(g.node(v).x) << "\" cy=\"" << f.Y(g.node(v).y)
      << "\" r=\"7\" fill=\"#fff\" stroke=\"#567\"/><text x=\"" << f.X(g.node(v).x) << "\" y=\""
      << f.Y(g.node(v).y) + 3 << "\" font-size=\"8\" text-anchor=\"middle\" fill=\"#345\">" << v
      << "</text>\n";
  }
  // Goals (squares) and, on a still picture, each drone's flown path.
  for (int i = 0; i < n; ++i) {
    const Node& goal = g.node(ep.task.goals[i]);
    s << "<rect x=\"" << f.X(goal.x) - 9 << "\" y=\"" << f.Y(goal.y) - 9
      << "\" width=\"18\" height=\"18\" fill=\"none\" stroke=\"" << Color(i)
      << "\" stroke-width=\"2.5\"/>\n";
    if (o.animate) continue;
    s << "<polyline fill=\"none\" stroke=\"" << Color(i)
      << "\" stroke-width=\"2\" stroke-opacity=\"0.7\" points=\"";
    const Node& start = g.node(ep.task.starts[i]);
    s << f.X(start.x) << "," << f.Y(start.y);
    for (const ReplayStep& st : ep.steps) {
      double x, y;
      Place(g, f, st.drones[i], &x, &y);
      s << " " << x << "," << y;
    }
    s << "\"/>\n";
  }
  // Collisions: a red ring where (and, animated, when) they happened.
  const double total = std::max(1, steps) * o.step_seconds;
  for (int t = 0; t < steps; ++t) {
    for (const Event& e : ep.steps[t].events) {
      if (e.type != EventType::kVertexCollision && e.type != EventType::kEdgeCollision) continue;
      if (!g.ValidNode(e.node)) continue;  // ReadReplay refuses these; a replay built in memory
      const Node& a = g.node(e.node);
      double x = f.X(a.x), y = f.Y(a.y);
      if (e.type == EventType::kEdgeCollision && g.ValidNode(e.node2)) {
        x = (x + f.X(g.node(e.node2).x)) / 2;
        y = (y + f.Y(g.node(e.node2).y)) / 2;
      }
      s << "<circle cx=\"" << x << "\" cy=\"" << y
        << "\" r=\"14\" fill=\"none\" stroke=\"#d00\" stroke-width=\"3\"";
      if (o.animate) {
        s << " opacity=\"0\"><set attributeName=\"opacity\" to=\"1\" begin=\""
          << (t + 1) * o.step_seconds << "s\" fill=\"freeze\"/></circle>\n";
      } else {
        s << "/>\n";
      }
    }
  }
  // Drones: at their last position, or moving step by step (linear between the recorded steps).
  for (int i = 0; i < n; ++i) {
    double x0 = f.X(g.node(ep.task.starts[i]).x), y0 = f.Y(g.node(ep.task.starts[i]).y);
    if (!o.animate) {
      double x = x0, y = y0;
      if (steps > 0) Place(g, f, ep.steps.back().drones[i], &x, &y);
      s << "<circle cx=\"" << x << "\" cy=\"" << y << "\" r=\"6\" fill=\"" << Color(i)
        << "\" stroke=\"#222\"/>\n";
      continue;
    }
    std::ostringstream xs, ys, keys, op;
    xs.setf(std::ios::fixed);
    ys.setf(std::ios::fixed);
    xs.precision(1);
    ys.precision(1);
    keys.precision(6);
    xs << x0;
    ys << y0;
    keys << 0;
    op << 1;
    for (int t = 0; t < steps; ++t) {
      double x, y;
      Place(g, f, ep.steps[t].drones[i], &x, &y);
      xs << ";" << x;
      ys << ";" << y;
      keys << ";" << static_cast<double>(t + 1) / steps;
      const DroneStatus st = ep.steps[t].drones[i].status;
      const bool gone = st == DroneStatus::kCrashed ||
                        (st == DroneStatus::kArrived && replay.header.world.vanish_at_goal);
      op << ";" << (gone ? 0.25 : 1);
    }
    s << "<circle r=\"6\" fill=\"" << Color(i) << "\" stroke=\"#222\" cx=\"" << x0 << "\" cy=\""
      << y0 << "\">";
    if (steps > 0) {
      s << "<animate attributeName=\"cx\" dur=\"" << total << "s\" values=\"" << xs.str()
        << "\" keyTimes=\"" << keys.str() << "\" fill=\"freeze\"/>"
        << "<animate attributeName=\"cy\" dur=\"" << total << "s\" values=\"" << ys.str()
        << "\" keyTimes=\"" << keys.str() << "\" fill=\"freeze\"/>"
        << "<animate attributeName=\"opacity\" dur=\"" << total << "s\" values=\"" << op.str()
        << "\" keyTimes=\"" << keys.str() << "\" calcMode=\"discrete\" fill=\"freeze\"/>";
    }
    s << "</circle>\n";
  }
  if (o.animate && steps > 0) {  // a progress bar: the episode's time
    s << "<rect x=\"24\" y=\"" << o.height - 14 << "\" width=\"0\" height=\"6\" fill=\"#567\">"
      << "<animate attributeName=\"width\" from=\"0\" to=\"" << o.width - 48 << "\" dur=\"" << total
      << "s\" fill=\"freeze\"/></rect>\n";
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace skylane
