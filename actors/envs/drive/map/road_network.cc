#include "actors/envs/drive/map/road_network.h"

#include <algorithm>
#include <cmath>
#include <deque>

namespace unthrottle::drive {

int RoadNetwork::Node(const std::string& name) {
  const auto found = node_ids_.find(name);
  if (found != node_ids_.end()) return found->second;
  const int id = static_cast<int>(node_names_.size());
  node_names_.push_back(name);
  node_ids_.emplace(name, id);
  roads_from_.emplace_back();
  return id;
}

int RoadNetwork::FindNode(const std::string& name) const {
  const auto found = node_ids_.find(name);
  return found == node_ids_.end() ? -1 : found->second;
}

namespace {

void ComputeBounds(Road* road) {
  double min_x = 1e300, max_x = -1e300, min_y = 1e300, max_y = -1e300;
  for (const Lane& lane : road->lanes) {
    const int samples = std::max(2, static_cast<int>(std::ceil(lane.length())) + 1);
    for (int i = 0; i < samples; ++i) {
      const double s = lane.length() * i / (samples - 1);
      for (double r : {-lane.width() / 2, lane.width() / 2}) {
        const Vec2 p = lane.Position(s, r);
        min_x = std::min(min_x, p.x);
        max_x = std::max(max_x, p.x);
        min_y = std::min(min_y, p.y);
        max_y = std::max(max_y, p.y);
      }
    }
  }
  road->min_x = min_x - 1;
  road->max_x = max_x + 1;
  road->min_y = min_y - 1;
  road->max_y = max_y + 1;
}

}  // namespace

int RoadNetwork::AddRoad(Road road) {
  ComputeBounds(&road);
  const int index = static_cast<int>(roads_.size());
  roads_from_[road.from].push_back(index);
  roads_.push_back(std::move(road));
  return index;
}

void RoadNetwork::Truncate(size_t count) {
  while (roads_.size() > count) {
    auto& from = roads_from_[roads_.back().from];
    from.erase(std::remove(from.begin(), from.end(), static_cast<int>(roads_.size()) - 1),
               from.end());
    roads_.pop_back();
  }
}

int RoadNetwork::FindRoad(int from, int to) const {
  if (from < 0 || from >= static_cast<int>(roads_from_.size())) return -1;
  for (int r : roads_from_[from]) {
    if (roads_[r].to == to) return r;
  }
  return -1;
}

const std::vector<int>& RoadNetwork::RoadsFrom(int node) const { return roads_from_[node]; }

std::vector<int> RoadNetwork::ShortestPath(int from, int to) const {
  std::vector<int> previous(node_names_.size(), -2);
  std::deque<int> queue{from};
  previous[from] = -1;
  while (!queue.empty()) {
    const int node = queue.front();
    queue.pop_front();
    if (node == to) break;
    for (int r : roads_from_[node]) {
      const int next = roads_[r].to;
      if (previous[next] != -2) continue;
      previous[next] = node;
      queue.push_back(next);
    }
  }
  if (previous[to] == -2) return {};
  std::vector<int> path;
  for (int node = to; node != -1; node = previous[node]) path.push_back(node);
  std::reverse(path.begin(), path.end());
  return path;
}

bool RoadNetwork::LanesAt(Vec2 p, double heading, bool heading_filter,
                          std::vector<LaneRef>* out) const {
  out->clear();
  bool any = false;
  thread_local std::vector<std::pair<double, LaneRef>> found;
  found.clear();
  const Vec2 forward = Heading(heading);
  for (int r = 0; r < static_cast<int>(roads_.size()); ++r) {
    const Road& road = roads_[r];
    if (p.x < road.min_x || p.x > road.max_x || p.y < road.min_y || p.y > road.max_y) continue;
    for (int l = 0; l < static_cast<int>(road.lanes.size()); ++l) {
      const Lane& lane = road.lanes[l];
      double s, lat;
      lane.LocalCoordinates(p, &s, &lat);
      if (!(std::fabs(lat) <= lane.width() / 2 && s >= -1.0 && s <= lane.length() + 1.0)) continue;
      any = true;
      if (heading_filter && Dot(Heading(lane.HeadingAt(s)), forward) <= 0) continue;
      const double distance =
          std::fabs(lat) + std::fmax(s - lane.length(), 0.0) + std::fmax(-s, 0.0);
      found.push_back({distance, LaneRef{r, l}});
    }
  }
  std::stable_sort(found.begin(), found.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [distance, ref] : found) out->push_back(ref);
  return any;
}

}  // namespace unthrottle::drive
