#include "features/orb/quadtree_distribution.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace geoflow {
namespace {

struct Node {
  float x0, y0, x1, y1;
  std::vector<int> members;
};

bool expandable(const Node& n) {
  // Below one pixel, integer detector positions cannot be told apart any more.
  return n.members.size() > 1 && std::max(n.x1 - n.x0, n.y1 - n.y0) > 1.0f;
}

// The non-empty quarters of `n`, in row-major order.
std::vector<Node> split(const Node& n, const std::vector<DistributionCandidate>& c) {
  const float xm = 0.5f * (n.x0 + n.x1), ym = 0.5f * (n.y0 + n.y1);
  Node q[4] = {{n.x0, n.y0, xm, ym, {}},
               {xm, n.y0, n.x1, ym, {}},
               {n.x0, ym, xm, n.y1, {}},
               {xm, ym, n.x1, n.y1, {}}};
  for (int i : n.members) {
    const int quarter = (c[static_cast<std::size_t>(i)].x < xm ? 0 : 1) +
                        (c[static_cast<std::size_t>(i)].y < ym ? 0 : 2);
    q[quarter].members.push_back(i);
  }
  std::vector<Node> children;
  for (Node& child : q) {
    if (!child.members.empty()) children.push_back(std::move(child));
  }
  return children;
}

}  // namespace

std::vector<int> distribute_quadtree(const std::vector<DistributionCandidate>& candidates,
                                     const cv::Rect2f& region, int target) {
  std::vector<int> kept;
  if (target <= 0 || candidates.empty() || !(region.width > 0.0f) || !(region.height > 0.0f)) {
    return kept;
  }
  // Roughly square initial nodes, so a wide image does not start with one tall node.
  const int nx = std::max(1, static_cast<int>(std::lround(region.width / region.height)));
  const int ny = std::max(1, static_cast<int>(std::lround(region.height / region.width)));
  const float w = region.width / nx, h = region.height / ny;
  std::vector<Node> nodes;
  {
    std::vector<Node> grid;
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        grid.push_back({region.x + i * w,
                        region.y + j * h,
                        region.x + (i + 1) * w,
                        region.y + (j + 1) * h,
                        {}});
      }
    }
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      const DistributionCandidate& c = candidates[k];
      if (!(c.x >= region.x && c.x < region.x + region.width && c.y >= region.y &&
            c.y < region.y + region.height)) {
        continue;
      }
      const int i = std::min(nx - 1, static_cast<int>((c.x - region.x) / w));
      const int j = std::min(ny - 1, static_cast<int>((c.y - region.y) / h));
      grid[static_cast<std::size_t>(j * nx + i)].members.push_back(static_cast<int>(k));
    }
    for (Node& n : grid) {
      if (!n.members.empty()) nodes.push_back(std::move(n));
    }
  }

  const std::size_t budget = static_cast<std::size_t>(target);
  // Breadth-first rounds while a full round cannot overshoot the budget.
  while (nodes.size() < budget) {
    std::size_t n_expandable = 0;
    for (const Node& n : nodes) n_expandable += expandable(n) ? 1 : 0;
    if (n_expandable == 0) break;
    if (nodes.size() + 3 * n_expandable > budget) break;
    std::vector<Node> next;
    for (Node& n : nodes) {
      if (!expandable(n)) {
        next.push_back(std::move(n));
        continue;
      }
      for (Node& child : split(n, candidates)) next.push_back(std::move(child));
    }
    nodes.swap(next);
  }

  // Then rounds in which every node splits once, the most populated first (ties: the older
  // node), stopping as soon as the budget is reached. Splitting each node once per round keeps
  // a dense cluster from taking all the remaining budget.
  if (nodes.size() < budget) {
    std::vector<bool> alive(nodes.size(), true);
    std::size_t live = nodes.size();
    while (live < budget) {
      std::vector<std::size_t> order;
      for (std::size_t k = 0; k < nodes.size(); ++k) {
        if (alive[k] && expandable(nodes[k])) order.push_back(k);
      }
      if (order.empty()) break;
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return nodes[a].members.size() > nodes[b].members.size();
      });
      for (std::size_t k : order) {
        std::vector<Node> children = split(nodes[k], candidates);
        alive[k] = false;
        live += children.size() - 1;
        for (Node& child : children) {
          nodes.push_back(std::move(child));
          alive.push_back(true);
        }
        if (live >= budget) break;
      }
    }
    std::vector<Node> live_nodes;
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      if (alive[k]) live_nodes.push_back(std::move(nodes[k]));
    }
    nodes.swap(live_nodes);
  }

  for (const Node& n : nodes) {
    int best = n.members.front();
    for (int i : n.members) {
      const float r = candidates[static_cast<std::size_t>(i)].response;
      const float rb = candidates[static_cast<std::size_t>(best)].response;
      if (r > rb || (r == rb && i < best)) best = i;
    }
    kept.push_back(best);
  }
  if (kept.size() > budget) {
    // The last split may overshoot by up to three: drop the weakest.
    std::sort(kept.begin(), kept.end(), [&](int a, int b) {
      const float ra = candidates[static_cast<std::size_t>(a)].response;
      const float rb = candidates[static_cast<std::size_t>(b)].response;
      return ra != rb ? ra > rb : a < b;
    });
    kept.resize(budget);
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

}  // namespace geoflow
