// `--bag`: a PointCloud2 and its tf from a ROS 1 bag (format 2.0).
//
// Debian's librosbag-dev cannot be compiled against here (its bag.h includes a ROS 1 pluginlib
// that Debian does not ship; pluginlib-dev is ROS 2's), so the bag's records are read directly:
// the format is small (http://wiki.ros.org/Bags/Format/2.0) and the messages are deserialised by
// roscpp's own serialisation. Chunks are read uncompressed (what `rosbag record` writes by
// default) or compressed with bz2 or lz4 (`rosbag record -j / --lz4`, `rosbag compress`), through
// Debian's libbz2 and liblz4 (rosbag's lz4 chunks are LZ4 frames).
#include "bag_frame.hpp"

#include "pretouch/core/error.hpp"

#ifdef PRETOUCH_WITH_ROS_MSGS
#include <bzlib.h>
#include <lz4frame.h>
#include <ros/serialization.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>
#include <tf2_msgs/TFMessage.h>

#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <vector>

#include "pretouch/perception/recorded_frame.hpp"
#endif

namespace pretouch::cli {

#ifdef PRETOUCH_WITH_ROS_MSGS
namespace {

std::string bare(const std::string& topic) {
  return !topic.empty() && topic[0] == '/' ? topic.substr(1) : topic;
}

/// One record: its header fields and its data, as bytes of the bag.
struct Record {
  std::map<std::string, std::string> fields;
  const std::uint8_t* data = nullptr;
  std::uint32_t data_len = 0;
  int op() const {
    auto it = fields.find("op");
    return it == fields.end() || it->second.size() != 1 ? -1 : std::uint8_t(it->second[0]);
  }
  std::uint32_t u32(const std::string& name) const {
    auto it = fields.find(name);
    std::uint32_t v = 0;
    if (it != fields.end() && it->second.size() >= 4) std::memcpy(&v, it->second.data(), 4);
    return v;
  }
};

/// Walks the records in [p, end); false on a truncated one.
template <class F>
bool forEachRecord(const std::uint8_t* p, const std::uint8_t* end, F&& f) {
  auto read32 = [&](std::uint32_t* v) {
    if (end - p < 4) return false;
    std::memcpy(v, p, 4);
    p += 4;
    return true;
  };
  while (p < end) {
    Record r;
    std::uint32_t header_len = 0;
    if (!read32(&header_len) || std::uint64_t(end - p) < header_len) return false;
    const std::uint8_t* h = p;
    const std::uint8_t* h_end = p + header_len;
    while (h < h_end) {
      std::uint32_t len = 0;
      if (h_end - h < 4) return false;
      std::memcpy(&len, h, 4);
      h += 4;
      if (std::uint64_t(h_end - h) < len) return false;
      const std::string field(reinterpret_cast<const char*>(h), len);
      h += len;
      const auto eq = field.find('=');
      if (eq == std::string::npos) return false;
      r.fields[field.substr(0, eq)] = field.substr(eq + 1);
    }
    p = h_end;
    if (!read32(&r.data_len) || std::uint64_t(end - p) < r.data_len) return false;
    r.data = p;
    p += r.data_len;
    f(r);
  }
  return true;
}

/// A compressed chunk's records, decompressed into `out` (the chunk's `size` field says how
/// many bytes they are); false, with `why`, when the data does not decompress to that size.
bool decompressChunk(const Record& r, const std::string& how, std::vector<std::uint8_t>* out,
                     std::string* why) {
  const std::uint32_t size = r.u32("size");
  // A chunk is what rosbag buffers before writing (768 KiB by default): a size past 1 GiB is a
  // broken header, not a chunk to allocate for.
  if (size > (1u << 30)) {
    *why = "a chunk claims " + std::to_string(size) + " bytes uncompressed";
    return false;
  }
  out->assign(size, 0);
  if (how == "bz2") {
    unsigned int len = size;
    const int rc = BZ2_bzBuffToBuffDecompress(
        reinterpret_cast<char*>(out->data()), &len,
        const_cast<char*>(reinterpret_cast<const char*>(r.data)), r.data_len, 0, 0);
    if (rc != BZ_OK || len != size) {
      *why = "a bz2 chunk does not decompress (bzip2 error " + std::to_string(rc) + ")";
      return false;
    }
    return true;
  }
  if (how == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) {
      *why = "no lz4 decompression context";
      return false;
    }
    std::size_t out_pos = 0, in_pos = 0, ret = 1;
    while (ret != 0 && in_pos < r.data_len) {
      std::size_t dst = size - out_pos, src = r.data_len - in_pos;
      ret = LZ4F_decompress(ctx, out->data() + out_pos, &dst, r.data + in_pos, &src, nullptr);
      if (LZ4F_isError(ret)) {
        *why = std::string("an lz4 chunk does not decompress (") + LZ4F_getErrorName(ret) + ")";
        LZ4F_freeDecompressionContext(ctx);
        return false;
      }
      out_pos += dst, in_pos += src;
      if (dst == 0 && src == 0) break;  // no progress: the frame wants more than there is
    }
    LZ4F_freeDecompressionContext(ctx);
    if (ret != 0 || out_pos != size) {
      *why = "an lz4 chunk is truncated";
      return false;
    }
    return true;
  }
  *why = "its chunks are compressed as '" + how + "' (bz2 and lz4 are read)";
  return false;
}

template <class M>
M deserialise(const Record& r) {
  M m;
  ros::serialization::IStream in(const_cast<std::uint8_t*>(r.data), r.data_len);
  ros::serialization::deserialize(in, m);
  return m;
}

}  // namespace

DepthFrame loadBagFrame(const std::string& path, const std::string& topic, int index,
                        const std::string& base_frame) {
  if (index < 0) throw Error("--index " + std::to_string(index) + ": must be 0 or more");
  std::ifstream file(path, std::ios::binary);
  if (!file) throw Error(path + ": no such file");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(file)),
                                        std::istreambuf_iterator<char>());
  const std::string magic = "#ROSBAG V2.0\n";
  if (bytes.size() < magic.size() || std::memcmp(bytes.data(), magic.data(), magic.size()) != 0)
    throw Error(path + ": not a ROS 1 bag (format 2.0)");

  // Connections (id -> topic, type), every transform, and the chosen cloud's record.
  std::map<std::uint32_t, std::pair<std::string, std::string>> connections;
  tf2::BufferCore tf(ros::Duration(1e6));
  std::vector<std::uint8_t> cloud_bytes;
  Record cloud_record;
  int clouds = 0;
  std::string problem;
  std::function<void(const Record&)> visit = [&](const Record& r) {
    if (!problem.empty()) return;
    switch (r.op()) {
      case 0x05: {  // chunk: the records inside
        const auto c = r.fields.find("compression");
        if (c != r.fields.end() && c->second != "none") {
          std::vector<std::uint8_t> plain;
          if (!decompressChunk(r, c->second, &plain, &problem)) return;
          if (!forEachRecord(plain.data(), plain.data() + plain.size(), visit))
            problem = "a chunk is truncated";
          break;
        }
        if (!forEachRecord(r.data, r.data + r.data_len, visit)) problem = "a chunk is truncated";
        break;
      }
      case 0x07: {  // connection: topic and type (the type in the data's own header)
        std::string type;
        // The data is a bare field list (no lengths around it): parse it as one header.
        const std::uint8_t* h = r.data;
        const std::uint8_t* h_end = r.data + r.data_len;
        while (h_end - h >= 4) {
          std::uint32_t len = 0;
          std::memcpy(&len, h, 4);
          h += 4;
          if (std::uint64_t(h_end - h) < len) break;
          const std::string field(reinterpret_cast<const char*>(h), len);
          h += len;
          if (field.rfind("type=", 0) == 0) type = field.substr(5);
        }
        connections[r.u32("conn")] = {r.fields.count("topic") ? r.fields.at("topic") : "", type};
        break;
      }
      case 0x02: {  // message data
        const auto it = connections.find(r.u32("conn"));
        if (it == connections.end()) return;
        const std::string t = bare(it->second.first);
        if (t == "tf" || t == "tf_static") {
          try {
            for (const auto& tr : deserialise<tf2_msgs::TFMessage>(r).transforms)
              tf.setTransform(tr, "bag", t == "tf_static");
          } catch (const std::exception& e) {
            problem = "a message on /" + t + " does not deserialise (" + e.what() + ")";
          }
        } else if (t == bare(topic)) {
          if (it->second.second != "sensor_msgs/PointCloud2") {
            problem = topic + " holds " + it->second.second + ", not sensor_msgs/PointCloud2";
            return;
          }
          if (clouds++ == index) {
            cloud_bytes.assign(r.data, r.data + r.data_len);
            cloud_record = r;
          }
        }
        break;
      }
      default:
        break;
    }
  };
  if (!forEachRecord(bytes.data() + magic.size(), bytes.data() + bytes.size(), visit) &&
      problem.empty())
    problem = "the file is truncated";
  if (!problem.empty()) throw Error(path + ": " + problem);
  if (clouds == 0) {
    std::set<std::string> list;
    for (const auto& [id, tt] : connections) list.insert(tt.first + " (" + tt.second + ")");
    std::string text;
    for (const auto& l : list) text += "\n  " + l;
    throw Error(path + ": no message on " + topic +
                "; the bag holds:" + (text.empty() ? std::string(" nothing") : text));
  }
  if (cloud_bytes.empty())
    throw Error(path + ": " + std::to_string(clouds) + " clouds on " + topic + "; --index " +
                std::to_string(index) + " must be below that");
  cloud_record.data = cloud_bytes.data();
  sensor_msgs::PointCloud2 cloud;
  try {
    cloud = deserialise<sensor_msgs::PointCloud2>(cloud_record);
  } catch (const std::exception& e) {
    throw Error(path + ": cloud " + std::to_string(index) + " on " + topic +
                " does not deserialise (" + e.what() + ")");
  }
  geometry_msgs::TransformStamped t;
  try {
    t = tf.lookupTransform(base_frame, cloud.header.frame_id, cloud.header.stamp);
  } catch (const tf2::TransformException& e) {
    throw Error(path + ": no transform " + base_frame + " <- " + cloud.header.frame_id +
                " at the cloud's stamp " + std::to_string(cloud.header.stamp.toSec()) +
                " in the bag's /tf and /tf_static (" + e.what() + ")");
  }
  bool has[3] = {false, false, false};
  for (const auto& f : cloud.fields)
    for (int a = 0; a < 3; ++a)
      if (f.name == std::string(1, "xyz"[a]) && f.datatype == sensor_msgs::PointField::FLOAT32)
        has[a] = true;
  if (!(has[0] && has[1] && has[2]) ||
      std::size_t(cloud.row_step) * cloud.height > cloud.data.size() ||
      std::size_t(cloud.point_step) * cloud.width > cloud.row_step)
    throw Error(path + ": the cloud on " + topic + " has no float32 x, y, z or is truncated");
  std::vector<Vec3f> pts;
  pts.reserve(std::size_t(cloud.width) * cloud.height);
  sensor_msgs::PointCloud2ConstIterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
  for (; x != x.end(); ++x, ++y, ++z) pts.emplace_back(*x, *y, *z);
  const auto& q = t.transform.rotation;
  Pose world_T_camera = Pose::Identity();
  world_T_camera.linear() = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  world_T_camera.translation() =
      Vec3(t.transform.translation.x, t.transform.translation.y, t.transform.translation.z);
  try {
    return depthFrameFromOrganised(std::move(pts), int(cloud.width), int(cloud.height),
                                   world_T_camera, cloud.header.stamp.toSec());
  } catch (const Error& e) {
    throw Error(path + ": the cloud on " + topic + ": " + e.what());
  }
}
#else
DepthFrame loadBagFrame(const std::string& path, const std::string&, int, const std::string&) {
  throw Error(path +
              ": this pretouch was built without ROS 1, so it cannot read bags; install it "
              "(scripts/setup does: ros-core libroscpp-dev libsensor-msgs-dev "
              "libtf2-ros-dev ...) and rebuild");
}
#endif

}  // namespace pretouch::cli
