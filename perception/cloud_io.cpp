#include "perception/cloud_io.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "core/bounds.h"
#include "core/error.h"
#include "core/file_io.h"

namespace wts {
namespace {

constexpr size_t kRecordBytes = 3 * sizeof(float) + 1 + sizeof(uint16_t);  // x y z label segment

template <typename T>
void Put(std::string* out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));  // x86-64 is little-endian, as the header declares
  out->append(bytes, sizeof(T));
}

}  // namespace

void WriteCloudPly(const SegmentedCloud& cloud, const std::filesystem::path& file) {
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\n"
         << "comment wts segmented cloud, world frame W, metres\n"
         << "comment label: 0 table, 1 target, 2 obstacle, 3 structure\n"
         << "element vertex " << cloud.Size() << "\n"
         << "property float x\nproperty float y\nproperty float z\n"
         << "property uchar label\nproperty ushort segment\nend_header\n";
  std::string bytes = header.str();
  bytes.reserve(bytes.size() + cloud.Size() * kRecordBytes);
  for (size_t i = 0; i < cloud.Size(); ++i) {
    for (int k = 0; k < 3; ++k) Put(&bytes, cloud.points[i][k]);
    Put(&bytes, static_cast<uint8_t>(cloud.labels[i]));
    Put(&bytes, cloud.segments[i]);
  }
  WriteFileAtomic(file, bytes);
}

SegmentedCloud ReadCloudPly(const std::filesystem::path& file) {
  const std::string bytes = ReadFile(file);
  const std::string name = file.string();
  const size_t end = bytes.find("end_header\n");
  if (bytes.rfind("ply\n", 0) != 0 || end == std::string::npos) throw InputError(name + ": not a PLY file");
  std::istringstream header(bytes.substr(0, end));
  std::string line;
  size_t count = 0;
  bool count_seen = false;
  while (std::getline(header, line)) {
    if (line.rfind("element vertex ", 0) == 0) {
      const std::string text = line.substr(15);
      const bool digits =  // at most 18 digits: stoull cannot throw and count * kRecordBytes cannot wrap
          !text.empty() && text.size() <= 18 && text.find_first_not_of("0123456789") == std::string::npos;
      if (!digits) throw InputError(name + ": element vertex '" + text + "' is not a vertex count");
      count = std::stoull(text);
      count_seen = true;
    }
  }
  if (!count_seen) throw InputError(name + ": no 'element vertex' line");
  const size_t body = end + std::strlen("end_header\n");
  if ((bytes.size() - body) % kRecordBytes != 0 || (bytes.size() - body) / kRecordBytes != count)
    throw InputError(name + ": expected " + std::to_string(count) +
                     " wts cloud records, the file size disagrees");
  SegmentedCloud cloud;
  cloud.points.resize(count);
  cloud.labels.resize(count);
  cloud.segments.resize(count);
  const char* p = bytes.data() + body;
  for (size_t i = 0; i < count; ++i, p += kRecordBytes) {
    std::memcpy(cloud.points[i].data(), p, 3 * sizeof(float));
    for (int k = 0; k < 3; ++k)  // the message is built only for a point out of bounds
      if (!(std::abs(cloud.points[i][k]) <= kMaxCoordinate))
        CheckedCoordinate(cloud.points[i][k], name + ": vertex " + std::to_string(i) + " " + "xyz"[k]);
    const uint8_t label = static_cast<uint8_t>(p[12]);
    if (label > 3)
      throw InputError(name + ": vertex " + std::to_string(i) + ": label " + std::to_string(label) +
                       " is not 0..3");
    cloud.labels[i] = static_cast<PointLabel>(label);
    std::memcpy(&cloud.segments[i], p + 13, sizeof(uint16_t));
  }
  return cloud;
}

}  // namespace wts
