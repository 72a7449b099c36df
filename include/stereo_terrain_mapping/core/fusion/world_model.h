// The world model of KinFu LS: surface that leaves the moving volume, kept in an OctoMap octree at map
// resolution so that it stays small however far the robot walks. The octree stays behind this interface:
// callers need no OctoMap headers.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <Eigen/Core>

namespace stm {

class WorldModel {
 public:
  explicit WorldModel(double resolution_m);
  ~WorldModel();
  WorldModel(const WorldModel&) = delete;
  WorldModel& operator=(const WorldModel&) = delete;

  double resolutionM() const;
  // Marks the cell holding a surface point occupied (one hit in OctoMap's log-odds).
  void insertSurfacePoint(const Eigen::Vector3f& p_world);
  void clear();

  // Deletes the cells farther than radius_m from centre (metres, 3D): what bounds the octree's memory on a
  // long walk. Returns the number of leaves deleted.
  size_t keepWithin(const Eigen::Vector3f& centre, double radius_m);
  // The octree's memory, bytes (OctoMap's own count of its nodes).
  size_t memoryBytes() const;

  size_t occupiedCells() const;
  // Centres and sizes of occupied leaves.
  void forEachOccupied(const std::function<void(const Eigen::Vector3f& centre, float size_m)>& visit) const;
  // Writes the compact binary format (.bt); false on an I/O error.
  bool saveBinary(const std::string& path) const;

 private:
  struct Tree;
  std::unique_ptr<Tree> tree_;
};

}  // namespace stm
