#include "aquaev/io/ros_messages.hpp"

#include <bit>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"

#include "le_bytes.hpp"
#include "message_layouts.hpp"

namespace aquaev::io::rosmsg {

static_assert(std::endian::native == std::endian::little,
              "the ROS1 decoders read little-endian bytes in place");

namespace {

// ---- message definitions (text as a bag's connection header carries it) -------------------------
#define AQUAEV_SEP \
  "\n================================================================================\n"
#define AQUAEV_HEADER_DEF "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n"
#define AQUAEV_QUAT_DEF \
  "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
#define AQUAEV_VEC3_DEF "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
#define AQUAEV_POINT_DEF "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
#define AQUAEV_POSE_DEF \
  "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"

constexpr std::string_view kEventArrayDef =
    "std_msgs/Header header\nuint32 height\nuint32 width\nEvent[] events\n" AQUAEV_SEP
        AQUAEV_HEADER_DEF AQUAEV_SEP
    "MSG: dvs_msgs/Event\nuint16 x\nuint16 y\ntime ts\nbool polarity\n";
constexpr std::string_view kPropheseeArrayDef =
    "std_msgs/Header header\nuint32 height\nuint32 width\nEvent[] events\n" AQUAEV_SEP
        AQUAEV_HEADER_DEF AQUAEV_SEP
    "MSG: prophesee_event_msgs/Event\nuint16 x\nuint16 y\ntime ts\nbool polarity\n";
constexpr std::string_view kEventPacketDef =
    "std_msgs/Header header\nuint32 height\nuint32 width\nuint64 seq\nuint64 time_base\n"
    "string encoding\nbool is_bigendian\nuint8[] events\n" AQUAEV_SEP AQUAEV_HEADER_DEF;
constexpr std::string_view kImuDef =
    "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] "
    "orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\nfloat64[9] "
    "angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\nfloat64[9] "
    "linear_acceleration_covariance\n" AQUAEV_SEP AQUAEV_HEADER_DEF AQUAEV_SEP AQUAEV_QUAT_DEF
        AQUAEV_SEP AQUAEV_VEC3_DEF;
constexpr std::string_view kPoseStampedDef =
    "std_msgs/Header header\ngeometry_msgs/Pose pose\n" AQUAEV_SEP AQUAEV_HEADER_DEF AQUAEV_SEP
        AQUAEV_POSE_DEF AQUAEV_SEP AQUAEV_POINT_DEF AQUAEV_SEP AQUAEV_QUAT_DEF;
constexpr std::string_view kTransformStampedDef =
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n" AQUAEV_SEP
        AQUAEV_HEADER_DEF AQUAEV_SEP
    "MSG: geometry_msgs/Transform\ngeometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion "
    "rotation\n" AQUAEV_SEP AQUAEV_VEC3_DEF AQUAEV_SEP AQUAEV_QUAT_DEF;
constexpr std::string_view kOdometryDef =
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance "
    "pose\ngeometry_msgs/TwistWithCovariance twist\n" AQUAEV_SEP AQUAEV_HEADER_DEF AQUAEV_SEP
    "MSG: geometry_msgs/PoseWithCovariance\ngeometry_msgs/Pose pose\nfloat64[36] "
    "covariance\n" AQUAEV_SEP AQUAEV_POSE_DEF AQUAEV_SEP AQUAEV_POINT_DEF AQUAEV_SEP AQUAEV_QUAT_DEF
        AQUAEV_SEP
    "MSG: geometry_msgs/TwistWithCovariance\ngeometry_msgs/Twist twist\nfloat64[36] "
    "covariance\n" AQUAEV_SEP
    "MSG: geometry_msgs/Twist\ngeometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 "
    "angular\n" AQUAEV_SEP AQUAEV_VEC3_DEF;

#undef AQUAEV_SEP
#undef AQUAEV_HEADER_DEF
#undef AQUAEV_QUAT_DEF
#undef AQUAEV_VEC3_DEF
#undef AQUAEV_POINT_DEF
#undef AQUAEV_POSE_DEF

// MD5 sums as ROS computes them (checked against genmsg in tests/scripts/ros_md5.py).
constexpr std::string_view kEventArrayMd5 = "5e8beee5a6c107e504c2e78903c224b8";
constexpr std::string_view kEventPacketMd5 = "8a6101b351a64529ac77bd8b71074e52";
constexpr std::string_view kImuMd5 = "6a62c6daae103f4ff57a132d6f95cec2";
constexpr std::string_view kPoseStampedMd5 = "d3812c3cbc69362b77dc0b19b345f8f5";
constexpr std::string_view kTransformStampedMd5 = "b5764a33bfeb3588febc2682852579b0";
constexpr std::string_view kOdometryMd5 = "cd5e73d190d741a2f92e81eda573aca7";

// ---- little-endian loads
// ---------------------------------------------------------------------------
using detail::ld16;
using detail::ld32;
using detail::ld64;

/// A bounds-checked cursor over one serialised message.
class Reader {
 public:
  Reader(std::span<const std::uint8_t> buf, const char* what)
      : p_(buf.data()), end_(buf.data() + buf.size()), what_(what) {}

  [[nodiscard]] std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }
  const std::uint8_t* take(std::size_t n) {
    if (n > remaining()) fail(n);
    const std::uint8_t* r = p_;
    p_ += n;
    return r;
  }
  std::uint8_t u8() { return *take(1); }
  std::uint32_t u32() { return ld32(take(4)); }
  std::uint64_t u64() { return ld64(take(8)); }
  double f64() {
    double d;
    std::memcpy(&d, take(8), 8);
    return d;
  }
  TimeNs time() {
    const std::uint8_t* q = take(8);
    return static_cast<TimeNs>(ld32(q)) * kNsPerSecond + static_cast<TimeNs>(ld32(q + 4));
  }
  std::string str() {
    const std::uint32_t n = u32();
    const std::uint8_t* q = take(n);
    return {reinterpret_cast<const char*>(q), n};
  }
  Header header() {
    Header h;
    h.seq = u32();
    h.stamp_ns = time();
    h.frame_id = str();
    return h;
  }
  Eigen::Vector3d vec3() {
    Eigen::Vector3d v;
    v.x() = f64();
    v.y() = f64();
    v.z() = f64();
    return v;
  }
  Eigen::Quaterniond quat() {
    const double x = f64(), y = f64(), z = f64(), w = f64();
    return {w, x, y, z};
  }
  void skip_f64(std::size_t n) { take(8 * n); }
  [[noreturn]] void fail(std::size_t need) const {
    throw InputError(fmt::format("truncated {} message: {} more bytes needed, {} left", what_, need,
                                 remaining()));
  }

 private:
  const std::uint8_t* p_;
  const std::uint8_t* end_;
  const char* what_;
};

/// Appends little-endian values to a byte vector.
class Writer {
 public:
  explicit Writer(std::vector<std::uint8_t>& out) : out_(out) { out_.clear(); }
  void raw(const void* p, std::size_t n) {
    if (n == 0) return;
    const std::size_t old = out_.size();
    out_.resize(old + n);
    std::memcpy(out_.data() + old, p, n);
  }
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u32(std::uint32_t v) { raw(&v, 4); }
  void u64(std::uint64_t v) { raw(&v, 8); }
  void f64(double v) { raw(&v, 8); }
  void time(TimeNs t) {
    std::uint32_t s = 0, ns = 0;
    split_time(t, s, ns);
    u32(s);
    u32(ns);
  }
  void str(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  void header(std::uint32_t seq, TimeNs stamp, std::string_view frame) {
    u32(seq);
    time(stamp);
    str(frame);
  }

 private:
  std::vector<std::uint8_t>& out_;
};

constexpr std::size_t kDvsEventBytes = 13;  // uint16 x, uint16 y, time ts, bool polarity

inline bool inside(std::uint32_t x, std::uint32_t y, std::uint32_t w, std::uint32_t h) {
  return x < w && y < h;
}

/// Event time arithmetic is unsigned 64-bit and wraps, as upstream's decoders compute it (a
/// time_base or stamp near the range's end in damaged data must not be signed overflow).
inline TimeNs wrap_time(std::uint64_t a, std::uint64_t b) { return static_cast<TimeNs>(a + b); }

}  // namespace

// ---- types
// ------------------------------------------------------------------------------------------
const MessageType& dvs_event_array_type() {
  static const MessageType t{"dvs_msgs/EventArray", kEventArrayMd5, kEventArrayDef};
  return t;
}
const MessageType& prophesee_event_array_type() {
  static const MessageType t{"prophesee_event_msgs/EventArray", kEventArrayMd5, kPropheseeArrayDef};
  return t;
}
const MessageType& event_packet_type() {
  static const MessageType t{"event_camera_msgs/EventPacket", kEventPacketMd5, kEventPacketDef};
  return t;
}
const MessageType& imu_type() {
  static const MessageType t{"sensor_msgs/Imu", kImuMd5, kImuDef};
  return t;
}
const MessageType& pose_stamped_type() {
  static const MessageType t{"geometry_msgs/PoseStamped", kPoseStampedMd5, kPoseStampedDef};
  return t;
}
const MessageType& transform_stamped_type() {
  static const MessageType t{"geometry_msgs/TransformStamped", kTransformStampedMd5,
                             kTransformStampedDef};
  return t;
}
const MessageType& odometry_type() {
  static const MessageType t{"nav_msgs/Odometry", kOdometryMd5, kOdometryDef};
  return t;
}

Kind kind_of(std::string_view type_name, std::string_view md5) {
  struct Entry {
    const MessageType* type;
    Kind kind;
  };
  const Entry entries[] = {{&dvs_event_array_type(), Kind::kEventArray},
                           {&prophesee_event_array_type(), Kind::kEventArray},
                           {&event_packet_type(), Kind::kEventPacket},
                           {&imu_type(), Kind::kImu},
                           {&pose_stamped_type(), Kind::kPoseStamped},
                           {&transform_stamped_type(), Kind::kTransformStamped},
                           {&odometry_type(), Kind::kOdometry}};
  for (const auto& e : entries) {
    if (e.type->name != type_name) continue;
    if (md5.empty() || md5 == "*" || md5 == e.type->md5) return e.kind;
    return Kind::kUnknown;
  }
  return Kind::kUnknown;
}

void split_time(TimeNs t_ns, std::uint32_t& sec, std::uint32_t& nsec) {
  if (t_ns < 0 || t_ns / kNsPerSecond > std::numeric_limits<std::uint32_t>::max()) {
    throw InputError(fmt::format("time {} ns cannot be stored as a ROS1 time", t_ns));
  }
  sec = static_cast<std::uint32_t>(t_ns / kNsPerSecond);
  nsec = static_cast<std::uint32_t>(t_ns % kNsPerSecond);
}

// ---- event arrays
// -----------------------------------------------------------------------------------
EventArrayInfo decode_event_array(std::span<const std::uint8_t> msg, EventArray& out) {
  Reader r(msg, "dvs_msgs/EventArray");
  EventArrayInfo info;
  info.header = r.header();
  info.height = r.u32();
  info.width = r.u32();
  info.count = r.u32();
  const std::uint64_t bytes = std::uint64_t{info.count} * kDvsEventBytes;
  if (bytes > r.remaining()) r.fail(static_cast<std::size_t>(bytes));
  const std::uint8_t* p = r.take(static_cast<std::size_t>(bytes));
  const std::size_t base = out.size();
  out.resize(base + info.count);
  Event* e = out.data() + base;
  for (std::uint32_t i = 0; i < info.count; ++i, p += kDvsEventBytes) {
    e[i].x = ld16(p);
    e[i].y = ld16(p + 2);
    e[i].t_ns = static_cast<TimeNs>(ld32(p + 4)) * kNsPerSecond + static_cast<TimeNs>(ld32(p + 8));
    e[i].polarity = p[12] != 0;
  }
  return info;
}

EventPacket parse_event_packet(std::span<const std::uint8_t> msg) {
  Reader r(msg, "event_camera_msgs/EventPacket");
  EventPacket p;
  p.header = r.header();
  p.height = r.u32();
  p.width = r.u32();
  p.seq = r.u64();
  p.time_base = r.u64();
  p.encoding = r.str();
  p.is_bigendian = r.u8() != 0;
  const std::uint32_t n = r.u32();
  p.events = {r.take(n), n};
  return p;
}

void PacketDecoder::decode(const EventPacket& packet, EventArray& out, bool drop_out_of_bounds) {
  if (packet.is_bigendian) {
    throw InputError(fmt::format("EventPacket encoding '{}': big-endian payloads are not supported",
                                 packet.encoding));
  }
  const bool drop = drop_out_of_bounds && packet.width > 0 && packet.height > 0;
  if (packet.encoding == "evt3") {
    decode_evt3(packet, out, drop);
  } else if (packet.encoding == "mono") {
    decode_mono(packet, out, drop);
  } else if (packet.encoding == "libcaer") {
    decode_libcaer(packet, out, drop);
  } else if (packet.encoding == "libcaer_cmp") {
    decode_libcaer_cmp(packet, out, drop);
  } else {
    throw InputError(fmt::format(
        "EventPacket encoding '{}' is not supported (known: evt3, mono, libcaer, libcaer_cmp)",
        packet.encoding));
  }
}

void PacketDecoder::decode_evt3(const EventPacket& p, EventArray& out, bool drop) {
  // Prophesee EVT 3.0 (aquaev/io/prophesee.hpp); sensor time is anchored to the first packet's
  // stamp with a valid time.
  const prophesee::Sink sink{&out, p.width, p.height, drop, &counts_};
  evt3_.decode(p.events, sink, p.header.stamp_ns);
}

void PacketDecoder::decode_mono(const EventPacket& p, EventArray& out, bool drop) {
  const std::size_t n = p.events.size() / 8;
  const std::uint8_t* b = p.events.data();
  out.reserve(out.size() + n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t v = ld64(b + 8 * i);
    const auto x = static_cast<std::uint16_t>((v >> 32) & 0xFFFF);
    const auto y = static_cast<std::uint16_t>((v >> 48) & 0x7FFF);
    const bool pol = (v >> 63) != 0;
    if (drop && !inside(x, y, p.width, p.height)) {
      ++counts_.out_of_bounds;
      continue;
    }
    out.push_back(Event{wrap_time(p.time_base, v & 0xFFFFFFFFull), x, y, pol});
    ++(pol ? counts_.on : counts_.off);
  }
}

void PacketDecoder::decode_libcaer(const EventPacket& p, EventArray& out, bool drop) {
  const std::size_t n = p.events.size() / 8;
  const std::uint8_t* b = p.events.data();
  std::uint64_t high = p.time_base;
  std::uint32_t last_low = 0;
  out.reserve(out.size() + n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t data = ld32(b + 8 * i);
    const std::uint32_t low = ld32(b + 8 * i + 4) & 0x7FFFFFFFu;  // int32 microseconds
    if (low < last_low) high += (std::uint64_t{1} << 31) * 1000;  // rollover inside the packet
    last_low = low;
    const auto x = static_cast<std::uint16_t>((data >> 17) & 0x7FFF);
    const auto y = static_cast<std::uint16_t>((data >> 2) & 0x7FFF);
    const bool pol = ((data >> 1) & 1) != 0;
    if (drop && !inside(x, y, p.width, p.height)) {
      ++counts_.out_of_bounds;
      continue;
    }
    out.push_back(Event{wrap_time(high, std::uint64_t{low} * 1000), x, y, pol});
    ++(pol ? counts_.on : counts_.off);
  }
}

void PacketDecoder::decode_libcaer_cmp(const EventPacket& p, EventArray& out, bool drop) {
  const std::size_t n = p.events.size() / 2;
  const std::uint8_t* b = p.events.data();
  std::uint64_t high = 0, low = 0;
  std::uint16_t x = 0, base_y = 0;
  bool pol = false;
  out.reserve(out.size() + n);
  auto emit = [&](std::uint16_t ex, std::uint16_t ey, bool epol) {
    if (drop && !inside(ex, ey, p.width, p.height)) {
      ++counts_.out_of_bounds;
      return;
    }
    out.push_back(Event{wrap_time(p.time_base, (high | low) * 1000), ex, ey, epol});
    ++(epol ? counts_.on : counts_.off);
  };
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint16_t w = ld16(b + 2 * i);
    switch (w >> 12) {
      case 0:  // TIME_HIGH
        high = static_cast<std::uint64_t>(w & 0xFFF) << 12;
        break;
      case 1:  // TIME_LOW
        low = w & 0xFFF;
        break;
      case 2:  // ADDR_X
        x = w & 0x7FF;
        break;
      case 3:  // ADDR_Y + polarity: one event at (x, y)
        emit(x, w & 0x7FF, ((w >> 11) & 1) != 0);
        break;
      case 4:  // VECT_BASE_Y + polarity
        base_y = w & 0x7FF;
        pol = ((w >> 11) & 1) != 0;
        break;
      case 5: {  // VECT_8: 8 valid bits from base y
        for (unsigned m = w & 0xFFu; m != 0; m &= m - 1) {
          emit(x, static_cast<std::uint16_t>(base_y + std::countr_zero(m)), pol);
        }
        base_y = static_cast<std::uint16_t>(base_y + 8);
        break;
      }
      default:
        ++counts_.unknown_words;
        break;
    }
  }
}

// ---- IMU and poses
// ----------------------------------------------------------------------------------
ImuSample decode_imu(std::span<const std::uint8_t> msg) {
  Reader r(msg, "sensor_msgs/Imu");
  return detail::read_imu(r);
}

PoseStamped decode_pose_stamped(std::span<const std::uint8_t> msg) {
  Reader r(msg, "geometry_msgs/PoseStamped");
  return detail::read_pose_stamped(r);
}

PoseStamped decode_transform_stamped(std::span<const std::uint8_t> msg) {
  Reader r(msg, "geometry_msgs/TransformStamped");
  return detail::read_transform_stamped(r);
}

PoseStamped decode_odometry(std::span<const std::uint8_t> msg) {
  Reader r(msg, "nav_msgs/Odometry");
  return detail::read_odometry(r);
}

// ---- serialisation
// ----------------------------------------------------------------------------------
void serialize_event_array(std::vector<std::uint8_t>& out, std::uint32_t seq, TimeNs stamp_ns,
                           std::string_view frame_id, const EventArray& events, int width,
                           int height) {
  if (width < 0 || height < 0) throw InputError("event array: negative sensor size");
  Writer w(out);
  w.header(seq, stamp_ns, frame_id);
  w.u32(static_cast<std::uint32_t>(height));
  w.u32(static_cast<std::uint32_t>(width));
  w.u32(static_cast<std::uint32_t>(events.size()));
  const std::size_t base = out.size();
  out.resize(base + events.size() * kDvsEventBytes);
  std::uint8_t* p = out.data() + base;
  for (const Event& e : events) {
    std::uint32_t s = 0, ns = 0;
    split_time(e.t_ns, s, ns);
    std::memcpy(p, &e.x, 2);
    std::memcpy(p + 2, &e.y, 2);
    std::memcpy(p + 4, &s, 4);
    std::memcpy(p + 8, &ns, 4);
    p[12] = e.polarity ? 1 : 0;
    p += kDvsEventBytes;
  }
}

void serialize_imu(std::vector<std::uint8_t>& out, std::uint32_t seq, std::string_view frame_id,
                   const ImuSample& s) {
  Writer w(out);
  w.header(seq, s.t_ns, frame_id);
  detail::write_imu_body(w, s);
}

void serialize_pose_stamped(std::vector<std::uint8_t>& out, std::uint32_t seq,
                            std::string_view frame_id, const PoseStamped& p) {
  Writer w(out);
  w.header(seq, p.t_ns, frame_id);
  detail::write_pose_body(w, p);
}

void serialize_event_packet(std::vector<std::uint8_t>& out, const EventPacket& p) {
  Writer w(out);
  w.header(p.header.seq, p.header.stamp_ns, p.header.frame_id);
  w.u32(p.height);
  w.u32(p.width);
  w.u64(p.seq);
  w.u64(p.time_base);
  w.str(p.encoding);
  w.u8(p.is_bigendian ? 1 : 0);
  w.u32(static_cast<std::uint32_t>(p.events.size()));
  w.raw(p.events.data(), p.events.size());
}

}  // namespace aquaev::io::rosmsg
