#include "perception/occupancy.h"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <sstream>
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

namespace {
constexpr const char* kBtFirstLine = "# Octomap OcTree binary file";
constexpr int kTreeDepth = 16;                                // OctoMap's: leaves at depth 16 at most
constexpr std::uintmax_t kMaxBtBytes = 256ull << 20;          // a scene's map at 1 cm is well under 1 MB
constexpr double kMinResolution = 1e-4, kMaxResolution = 10;  // m

struct BtHeader {
  std::string id;
  std::uint64_t size = 0;  // nodes
  double resolution = 0;   // m
  std::size_t data = 0;    // offset of the node data
};

// The text header of a .bt file ("# Octomap OcTree binary file", comment lines, "id", "size", "res", then
// "data"), every field present and in range. InputError naming the file and field otherwise.
BtHeader ParseBtHeader(const std::string& bytes, const std::string& file) {
  std::istringstream in(bytes);
  std::string line;
  if (!std::getline(in, line) || line.rfind(kBtFirstLine, 0) != 0)
    throw InputError(file + ": not an OctoMap binary (.bt) file (first line)");
  BtHeader h;
  bool has_size = false, has_res = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string key, value, extra;
    fields >> key >> value;
    if (key == "data" && value.empty()) {
      if (h.id.empty() || !has_size || !has_res)
        throw InputError(file + ": .bt header without " + (h.id.empty() ? "id" : !has_size ? "size" : "res"));
      const std::streamoff data = in.tellg();  // -1 when the data line ends the file without its newline
      if (data < 0) throw InputError(file + ": .bt data line without its newline (cut short?)");
      h.data = static_cast<std::size_t>(data);
      return h;
    }
    if (value.empty() || (fields >> extra))
      throw InputError(file + ": .bt header line '" + line + "': expected a key and one value");
    if (key == "id") {
      if (value != "OcTree") throw InputError(file + ": id " + value + ", expected OcTree");
      h.id = value;
    } else if (key == "size") {
      if (value.size() > 18 || value.find_first_not_of("0123456789") != std::string::npos)
        throw InputError(file + ": size " + value + ": expected a node count");
      h.size = std::stoull(value);  // at most 18 digits: cannot throw
      has_size = true;
    } else if (key == "res") {
      std::istringstream number(value);
      if (!(number >> h.resolution) || !number.eof() || !(h.resolution >= kMinResolution) ||
          !(h.resolution <= kMaxResolution))
        throw InputError(file + ": res " + value + ": expected a resolution in [1e-4, 10] m");
      has_res = true;
    } else {
      throw InputError(file + ": .bt header: unknown key '" + key + "'");
    }
  }
  throw InputError(file + ": .bt header without its data line (cut short?)");
}

// One inner node of the data: 2 bytes giving its 8 children's kinds (2 bits each, child i in bits 2i and
// 2i + 1: 00 unknown, 10 free leaf, 01 occupied leaf, 11 inner), then its inner children depth first in child
// order (OctoMap's readBinaryNode). Counts the nodes; InputError if the data runs out or goes too deep.
void WalkBtNode(const std::string& bytes, std::size_t* pos, int depth, std::uint64_t* nodes,
                const std::string& file) {
  if (depth >= kTreeDepth) throw InputError(file + ": node data deeper than the octree's 16 levels");
  if (bytes.size() - *pos < 2) throw InputError(file + ": node data cut short");
  const unsigned bits = static_cast<unsigned char>(bytes[*pos]) |
                        static_cast<unsigned>(static_cast<unsigned char>(bytes[*pos + 1])) << 8;
  *pos += 2;
  for (int i = 0; i < 8; ++i) *nodes += ((bits >> (2 * i)) & 3u) != 0;
  for (int i = 0; i < 8; ++i)
    if (((bits >> (2 * i)) & 3u) == 3u) WalkBtNode(bytes, pos, depth + 1, nodes, file);
}

// The node data must hold exactly `size` nodes and end the file (size 0: an empty tree, no data).
void CheckBtData(const std::string& bytes, const BtHeader& h, const std::string& file) {
  std::uint64_t nodes = 0;
  std::size_t pos = h.data;
  if (h.size > 0) {
    nodes = 1;  // the root
    WalkBtNode(bytes, &pos, 0, &nodes, file);
  }
  if (nodes != h.size)
    throw InputError(file + ": size " + std::to_string(h.size) + ", but the node data holds " +
                     std::to_string(nodes) + " nodes");
  if (pos != bytes.size())
    throw InputError(file + ": " + std::to_string(bytes.size() - pos) +
                     " trailing bytes after the node data");
}
}  // namespace

std::unique_ptr<octomap::OcTree> ReadOccupancyBt(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::error_code ec;
  const std::uintmax_t length = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(file + ": cannot read");
  if (length > kMaxBtBytes)
    throw InputError(file + ": " + std::to_string(length) + " bytes, more than an occupancy map of a scene");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(file + ": cannot read");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() != length) throw InputError(file + ": cannot read (changed while reading)");
  CheckBtData(bytes, ParseBtHeader(bytes, file), file);
  auto tree = std::make_unique<octomap::OcTree>(0.01);
  std::istringstream data(bytes);
  // OctoMap's readBinary reports progress on std::cerr ("Reading binary octree type OcTree"); our commands
  // keep stderr for errors only, so mute it for the call.
  std::streambuf* saved = std::cerr.rdbuf(nullptr);
  const bool ok = tree->readBinary(data);
  std::cerr.rdbuf(saved);
  if (!ok) throw InputError(file + ": not an OctoMap binary (.bt) file");
  return tree;
}

}  // namespace wts
