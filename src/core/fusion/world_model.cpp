#include "stereo_terrain_mapping/core/fusion/world_model.h"

#include <octomap/OcTree.h>

namespace stm {

struct WorldModel::Tree {
  explicit Tree(double resolution) : octree(resolution) {}
  octomap::OcTree octree;
};

WorldModel::WorldModel(double resolution_m) : tree_(new Tree(resolution_m)) {}
WorldModel::~WorldModel() = default;

double WorldModel::resolutionM() const { return tree_->octree.getResolution(); }

void WorldModel::insertSurfacePoint(const Eigen::Vector3f& p) {
  tree_->octree.updateNode(octomap::point3d(p.x(), p.y(), p.z()), true, true);
}

void WorldModel::clear() { tree_->octree.clear(); }

size_t WorldModel::keepWithin(const Eigen::Vector3f& centre, double radius_m) {
  auto& octree = tree_->octree;
  const double r2 = radius_m * radius_m;
  // The kept cells go into a new tree that then takes the old one's place: OctoMap's deleteNode leaves an
  // emptied inner node's child array behind and its destructor asserts on that. Pruned blocks (a save
  // prunes) are expanded first, so that every leaf is one cell.
  octree.expand();
  octomap::OcTree kept(octree.getResolution());
  size_t dropped = 0;
  for (auto it = octree.begin_leafs(); it != octree.end_leafs(); ++it) {
    const octomap::point3d c = it.getCoordinate();
    const double dx = c.x() - centre.x(), dy = c.y() - centre.y(), dz = c.z() - centre.z();
    if (dx * dx + dy * dy + dz * dz > r2)
      ++dropped;
    else
      kept.setNodeValue(it.getKey(), it->getLogOdds(), true);
  }
  kept.updateInnerOccupancy();
  octree.swapContent(kept);
  return dropped;
}

size_t WorldModel::memoryBytes() const { return tree_->octree.memoryUsage(); }

size_t WorldModel::occupiedCells() const {
  size_t n = 0;
  forEachOccupied([&n](const Eigen::Vector3f&, float) { ++n; });
  return n;
}

void WorldModel::forEachOccupied(const std::function<void(const Eigen::Vector3f&, float)>& visit) const {
  // Inner nodes carry lazily updated occupancy: refresh before reading.
  auto& octree = const_cast<octomap::OcTree&>(tree_->octree);
  octree.updateInnerOccupancy();
  for (auto it = octree.begin_leafs(); it != octree.end_leafs(); ++it) {
    if (!octree.isNodeOccupied(*it)) continue;
    const octomap::point3d c = it.getCoordinate();
    visit(Eigen::Vector3f(c.x(), c.y(), c.z()), static_cast<float>(it.getSize()));
  }
}

bool WorldModel::saveBinary(const std::string& path) const {
  auto& octree = const_cast<octomap::OcTree&>(tree_->octree);
  octree.updateInnerOccupancy();
  return octree.writeBinary(path);
}

}  // namespace stm
