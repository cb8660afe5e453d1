#include "aquaev/io/cdr.hpp"

#include <bit>
#include <cstring>
#include <limits>
#include <string>

#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"

#include "message_layouts.hpp"

namespace aquaev::io::cdr {

static_assert(std::endian::native == std::endian::little,
              "the CDR decoders read little-endian bytes in place");

namespace {

using rosmsg::Kind;

constexpr std::size_t kEncapsulationBytes = 4;

/// A bounds-checked, alignment-aware cursor over one CDR message.
class Cursor {
 public:
  Cursor(std::span<const std::uint8_t> msg, const char* what) : what_(what) {
    if (msg.size() < kEncapsulationBytes) {
      throw InputError(fmt::format("truncated {} message: {} bytes, no CDR encapsulation header",
                                   what, msg.size()));
    }
    if (msg[0] != 0x00 || msg[1] != 0x01) {
      throw InputError(fmt::format(
          "{} message: CDR encapsulation {:02x} {:02x} is not supported (only 00 01, CDR little "
          "endian, as ROS2 writes it)",
          what, msg[0], msg[1]));
    }
    base_ = msg.data() + kEncapsulationBytes;
    size_ = msg.size() - kEncapsulationBytes;
  }

  [[nodiscard]] std::size_t remaining() const { return pos_ <= size_ ? size_ - pos_ : 0; }
  void align(std::size_t n) { pos_ = (pos_ + n - 1) & ~(n - 1); }
  const std::uint8_t* take(std::size_t n) {
    if (pos_ > size_ || n > size_ - pos_) fail(n);
    const std::uint8_t* r = base_ + pos_;
    pos_ += n;
    return r;
  }
  template <class T>
  T prim() {
    align(sizeof(T));
    T v;
    std::memcpy(&v, take(sizeof(T)), sizeof(T));
    return v;
  }
  TimeNs time() {
    const auto sec = prim<std::int32_t>();
    const auto nsec = prim<std::uint32_t>();
    return static_cast<TimeNs>(sec) * kNsPerSecond + static_cast<TimeNs>(nsec);
  }
  std::string str() {
    const auto n = prim<std::uint32_t>();
    const std::uint8_t* q = take(n);
    std::size_t len = n;
    if (len > 0 && q[len - 1] == 0) --len;  // the terminating NUL
    return {reinterpret_cast<const char*>(q), len};
  }
  rosmsg::Header header() {
    rosmsg::Header h;
    h.stamp_ns = time();
    h.frame_id = str();
    return h;
  }
  void skip_f64(std::size_t n) {
    align(8);
    take(8 * n);
  }
  Eigen::Vector3d vec3() {
    Eigen::Vector3d v;
    v.x() = prim<double>();
    v.y() = prim<double>();
    v.z() = prim<double>();
    return v;
  }
  Eigen::Quaterniond quat() {
    const double x = prim<double>(), y = prim<double>(), z = prim<double>(), w = prim<double>();
    return {w, x, y, z};
  }
  [[noreturn]] void fail(std::size_t need) const {
    throw InputError(fmt::format("truncated {} message: {} more bytes needed, {} left", what_, need,
                                 remaining()));
  }

 private:
  const std::uint8_t* base_ = nullptr;
  std::size_t size_ = 0, pos_ = 0;
  const char* what_;
};

/// Appends CDR little-endian values (with alignment padding) after an encapsulation header.
class Writer {
 public:
  explicit Writer(std::vector<std::uint8_t>& out) : out_(out) {
    out_.assign({0x00, 0x01, 0x00, 0x00});
  }
  void align(std::size_t n) {
    const std::size_t pos = out_.size() - kEncapsulationBytes;
    out_.resize(out_.size() + ((n - pos % n) % n), 0);
  }
  void raw(const void* p, std::size_t n) {
    if (n == 0) return;
    const std::size_t old = out_.size();
    out_.resize(old + n);
    std::memcpy(out_.data() + old, p, n);
  }
  template <class T>
  void prim(T v) {
    align(sizeof(T));
    raw(&v, sizeof(T));
  }
  void time(TimeNs t) {
    const TimeNs sec = t >= 0 ? t / kNsPerSecond : -((-t + kNsPerSecond - 1) / kNsPerSecond);
    if (sec < std::numeric_limits<std::int32_t>::min() ||
        sec > std::numeric_limits<std::int32_t>::max()) {
      throw InputError(fmt::format("time {} ns cannot be stored as a ROS2 time", t));
    }
    prim(static_cast<std::int32_t>(sec));
    prim(static_cast<std::uint32_t>(t - sec * kNsPerSecond));
  }
  void str(std::string_view s) {
    prim(static_cast<std::uint32_t>(s.size() + 1));
    raw(s.data(), s.size());
    out_.push_back(0);
  }
  void header(TimeNs stamp, std::string_view frame) {
    time(stamp);
    str(frame);
  }
  void f64(double v) { prim(v); }

 private:
  std::vector<std::uint8_t>& out_;
};

}  // namespace

Kind kind_of(std::string_view t) {
  if (t == "dvs_msgs/msg/EventArray" || t == "prophesee_event_msgs/msg/EventArray")
    return Kind::kEventArray;
  if (t == "event_camera_msgs/msg/EventPacket") return Kind::kEventPacket;
  if (t == "sensor_msgs/msg/Imu") return Kind::kImu;
  if (t == "geometry_msgs/msg/PoseStamped") return Kind::kPoseStamped;
  if (t == "geometry_msgs/msg/TransformStamped") return Kind::kTransformStamped;
  if (t == "nav_msgs/msg/Odometry") return Kind::kOdometry;
  return Kind::kUnknown;
}

rosmsg::EventArrayInfo decode_event_array(std::span<const std::uint8_t> msg, EventArray& out) {
  Cursor c(msg, "dvs_msgs/msg/EventArray");
  rosmsg::EventArrayInfo info;
  info.header = c.header();
  info.height = c.prim<std::uint32_t>();
  info.width = c.prim<std::uint32_t>();
  info.count = c.prim<std::uint32_t>();
  // Event {uint16 x, uint16 y, Time ts (int32 sec, uint32 nanosec), bool polarity}. The count
  // leaves the cursor 4-aligned, so the layout is fixed: event 0 takes 13 bytes (sec at +4), each
  // later one starts 2-aligned 14 + 16 (k - 1) bytes in, with x, y, (2 padding) sec, nanosec,
  // polarity at +0, +2, +6, +10, +14.
  if (info.count == 0) return info;
  const std::uint64_t need = 13 + 16 * (std::uint64_t{info.count} - 1);
  if (need > c.remaining()) c.fail(static_cast<std::size_t>(need));
  const std::uint8_t* p = c.take(static_cast<std::size_t>(need));
  const std::size_t base = out.size();
  out.resize(base + info.count);
  Event* e = out.data() + base;
  const auto event = [](const std::uint8_t* q, int sec_at) {
    std::uint16_t x, y;
    std::int32_t sec;
    std::uint32_t nsec;
    std::memcpy(&x, q, 2);
    std::memcpy(&y, q + 2, 2);
    std::memcpy(&sec, q + sec_at, 4);
    std::memcpy(&nsec, q + sec_at + 4, 4);
    return Event{static_cast<TimeNs>(sec) * kNsPerSecond + static_cast<TimeNs>(nsec), x, y,
                 q[sec_at + 8] != 0};
  };
  e[0] = event(p, 4);
  for (std::uint32_t i = 1; i < info.count; ++i) e[i] = event(p + 14 + 16 * (i - 1), 6);
  return info;
}

rosmsg::EventPacket parse_event_packet(std::span<const std::uint8_t> msg) {
  Cursor c(msg, "event_camera_msgs/msg/EventPacket");
  rosmsg::EventPacket p;
  p.header = c.header();
  p.height = c.prim<std::uint32_t>();
  p.width = c.prim<std::uint32_t>();
  p.seq = c.prim<std::uint64_t>();
  p.time_base = c.prim<std::uint64_t>();
  p.encoding = c.str();
  p.is_bigendian = c.prim<std::uint8_t>() != 0;
  const auto n = c.prim<std::uint32_t>();
  p.events = {c.take(n), n};
  return p;
}

ImuSample decode_imu(std::span<const std::uint8_t> msg) {
  Cursor c(msg, "sensor_msgs/msg/Imu");
  return detail::read_imu(c);
}

PoseStamped decode_pose_stamped(std::span<const std::uint8_t> msg) {
  Cursor c(msg, "geometry_msgs/msg/PoseStamped");
  return detail::read_pose_stamped(c);
}

PoseStamped decode_transform_stamped(std::span<const std::uint8_t> msg) {
  Cursor c(msg, "geometry_msgs/msg/TransformStamped");
  return detail::read_transform_stamped(c);
}

PoseStamped decode_odometry(std::span<const std::uint8_t> msg) {
  Cursor c(msg, "nav_msgs/msg/Odometry");
  return detail::read_odometry(c);
}

void serialize_event_packet(std::vector<std::uint8_t>& out, const rosmsg::EventPacket& p) {
  Writer w(out);
  w.header(p.header.stamp_ns, p.header.frame_id);
  w.prim(p.height);
  w.prim(p.width);
  w.prim(p.seq);
  w.prim(p.time_base);
  w.str(p.encoding);
  w.prim(static_cast<std::uint8_t>(p.is_bigendian ? 1 : 0));
  w.prim(static_cast<std::uint32_t>(p.events.size()));
  w.raw(p.events.data(), p.events.size());
}

void serialize_event_array(std::vector<std::uint8_t>& out, TimeNs stamp_ns,
                           std::string_view frame_id, const EventArray& events, int width,
                           int height) {
  if (width < 0 || height < 0) throw InputError("event array: negative sensor size");
  Writer w(out);
  w.header(stamp_ns, frame_id);
  w.prim(static_cast<std::uint32_t>(height));
  w.prim(static_cast<std::uint32_t>(width));
  w.prim(static_cast<std::uint32_t>(events.size()));
  for (const Event& e : events) {
    w.prim(e.x);
    w.prim(e.y);
    w.time(e.t_ns);
    w.prim(static_cast<std::uint8_t>(e.polarity ? 1 : 0));
  }
}

void serialize_imu(std::vector<std::uint8_t>& out, std::string_view frame_id, const ImuSample& s) {
  Writer w(out);
  w.header(s.t_ns, frame_id);
  detail::write_imu_body(w, s);
}

void serialize_pose_stamped(std::vector<std::uint8_t>& out, std::string_view frame_id,
                            const PoseStamped& p) {
  Writer w(out);
  w.header(p.t_ns, frame_id);
  detail::write_pose_body(w, p);
}

}  // namespace aquaev::io::cdr
