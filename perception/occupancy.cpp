#include "perception/occupancy.h"

#include <fstream>

#include <cmath>
#include <string>

#include "core/error.h"
#include "core/file_io.h"

namespace wts {

std::unique_ptr<octomap::OcTree> BuildOccupancy(const std::vector<SensorView>& views,
                                                const OccupancyOptions& options) {
  if (!(options.resolution > 0.0) || !std::isfinite(options.resolution)) {
    throw InputError("BuildOccupancy: resolution must be positive and finite, got " +
                     std::to_string(options.resolution));
  }
  if (!(options.downsample >= 0.0) || !std::isfinite(options.downsample)) {
    throw InputError("BuildOccupancy: downsample must be >= 0 and finite, got " +
                     std::to_string(options.downsample));
  }
  if (std::isnan(options.max_range)) throw InputError("BuildOccupancy: max_range is NaN");
  // OctoMap reads a negative range as "unlimited"; so do we for any range <= 0 or infinite.
  const double max_range =
      options.max_range > 0.0 && std::isfinite(options.max_range) ? options.max_range : -1.0;

  auto tree = std::make_unique<octomap::OcTree>(options.resolution);
  SegmentedCloud downsampled;  // reused across views
  octomap::Pointcloud scan;    // (N) world frame, reused across views
  for (size_t v = 0; v < views.size(); ++v) {
    const SensorView& view = views[v];
    if (!view.origin_W.allFinite()) {
      throw InputError("BuildOccupancy: view " + std::to_string(v) + " has a non-finite sensor origin");
    }
    const SegmentedCloud* cloud = &view.cloud;
    if (options.downsample > 0.0) {
      VoxelDownsample(view.cloud, options.downsample, &downsampled);
      cloud = &downsampled;
    } else if (cloud->labels.size() != cloud->points.size()) {
      throw InputError("BuildOccupancy: view " + std::to_string(v) + " has " +
                       std::to_string(cloud->points.size()) + " points but " +
                       std::to_string(cloud->labels.size()) + " labels");
    }
    scan.clear();
    scan.reserve(cloud->Size());
    for (size_t i = 0; i < cloud->Size(); ++i) {
      if (!options.include_target && cloud->labels[i] == Role::Target) continue;
      if (!options.include_table && cloud->labels[i] == Role::Table) continue;
      const Eigen::Vector3f& p = cloud->points[i];
      if (!p.allFinite()) {
        throw InputError("BuildOccupancy: view " + std::to_string(v) + " point " + std::to_string(i) +
                         " is not finite");
      }
      scan.push_back(p.x(), p.y(), p.z());
    }
    if (scan.size() == 0) continue;
    const octomap::point3d origin(static_cast<float>(view.origin_W.x()),
                                  static_cast<float>(view.origin_W.y()),
                                  static_cast<float>(view.origin_W.z()));
    // discretize=true casts one ray per end voxel instead of per point: much faster at 1 cm (a 640x480
    // cloud: 0.03-0.39 s instead of 0.26-0.66 s).
    tree->insertPointCloud(scan, origin, max_range, /*lazy_eval=*/false, /*discretize=*/true);
  }
  tree->updateInnerOccupancy();
  return tree;
}

void WriteOccupancy(const octomap::OcTree& tree, const std::string& file) {
  WriteAtomicWith(file, [&](const std::filesystem::path& temporary) {
    // OctoMap's .bt format: a text header, then the node data. We write the header ourselves rather than call
    // writeBinaryConst, because Debian's liboctomap prints " done." on stderr from it (our commands keep
    // stderr for errors). The tree is not pruned first (writeBinary would modify it).
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << "# Octomap OcTree binary file\n# (feel free to add / change comments, but leave the first line as "
           "it is!)\n#\n"
        << "id " << tree.getTreeType() << "\nsize " << tree.size() << "\nres " << tree.getResolution()
        << "\ndata\n";
    if (!out || !tree.writeBinaryData(out) || !out.flush()) throw IoError(file + ": cannot write the octree");
  });
}

}  // namespace wts
