#include "aquaev/io/packetizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "aquaev/core/time.hpp"

namespace aquaev::io {

namespace {
constexpr TimeNs kMinTime = std::numeric_limits<TimeNs>::min();
constexpr std::size_t kImuPeriodSamples = 16;  // steps used to estimate the nominal IMU period

bool by_time(const Event& a, const Event& b) { return a.t_ns < b.t_ns; }
}  // namespace

Packetizer::Packetizer(const SourceOptions& options, bool has_right, bool has_imu)
    : opt_(options),
      has_right_(has_right),
      has_imu_(has_imu),
      window_ns_(from_ms(options.sort_window_ms)),
      lookahead_ns_(std::max(from_ms(options.max_lookahead_ms), from_ms(options.sort_window_ms))),
      last_ref_(kMinTime) {}

void Packetizer::push(EventStream& s, std::span<const Event> events) {
  if (events.empty()) return;
  // Fast path: in order, after what is held, and after the last cut.
  const TimeNs held_max = s.any ? s.max_t : kMinTime;
  bool in_order = events.front().t_ns > last_ref_ && events.front().t_ns >= held_max;
  for (std::size_t i = 1; in_order && i < events.size(); ++i) {
    in_order = events[i].t_ns >= events[i - 1].t_ns;
  }
  if (in_order) {
    s.buf.insert(s.buf.end(), events.begin(), events.end());
    s.max_t = events.back().t_ns;
    s.any = true;
    return;
  }
  // Slow path: drop what is too late, count what is out of order, sort it into place.
  const std::size_t old_end = s.buf.size();
  TimeNs running = held_max;
  bool tail_sorted = true;
  for (const Event& e : events) {
    if (e.t_ns <= last_ref_) {
      ++stats_.dropped_late_events;
      continue;
    }
    if (e.t_ns < running) {
      ++stats_.resorted_events;
    } else {
      running = e.t_ns;
    }
    if (s.buf.size() > old_end && e.t_ns < s.buf.back().t_ns) tail_sorted = false;
    s.buf.push_back(e);
  }
  if (s.buf.size() == old_end) return;
  const auto mid = s.buf.begin() + static_cast<std::ptrdiff_t>(old_end);
  if (!tail_sorted) std::stable_sort(mid, s.buf.end(), by_time);
  if (old_end > s.head && mid->t_ns < (mid - 1)->t_ns) {
    std::inplace_merge(s.buf.begin() + static_cast<std::ptrdiff_t>(s.head), mid, s.buf.end(),
                       by_time);
  }
  s.max_t = std::max(held_max, s.buf.back().t_ns);
  s.any = true;
}

void Packetizer::add_events(int camera, std::span<const Event> events) {
  if (events.empty()) return;
  // The grid is anchored to the left (reference) camera's first message, whichever camera's
  // message came first: live, the two topics' first messages arrive in either order.
  if (!started_ && camera == 0) {
    started_ = true;
    TimeNs first = events.front().t_ns;
    for (const Event& e : events) first = std::min(first, e.t_ns);
    t_start_ = first - 1;
  }
  if (camera == 0) {
    const std::size_t before = left_.buf.size();
    push(left_, events);
    if (opt_.follow_left_messages && left_.buf.size() > before) {
      TimeNs m = kMinTime;
      for (const Event& e : events) {
        if (e.t_ns > last_ref_) m = std::max(m, e.t_ns);
      }
      pending_left_max_ = pending_left_any_ ? std::max(pending_left_max_, m) : m;
      pending_left_any_ = true;
    }
  } else {
    push(right_, events);
  }
}

void Packetizer::end_left_message() {
  if (!opt_.follow_left_messages || !pending_left_any_) return;
  const TimeNs last = left_boundaries_.empty() ? last_ref_ : left_boundaries_.back();
  if (pending_left_max_ > last) left_boundaries_.push_back(pending_left_max_);
  pending_left_any_ = false;
}

void Packetizer::add_imu(const ImuSample& s) {
  if (s.t_ns <= last_ref_) {  // its packet was cut already: cannot be placed in order
    ++stats_.imu_out_of_order;
    return;
  }
  if (imu_any_ && s.t_ns < imu_last_t_) {
    ++stats_.imu_out_of_order;
    auto it = std::upper_bound(imu_.begin(), imu_.end(), s.t_ns,
                               [](TimeNs t, const ImuSample& x) { return t < x.t_ns; });
    imu_.insert(it, s);
    return;
  }
  if (imu_any_) {
    const TimeNs dt = s.t_ns - imu_last_t_;
    if (imu_period_ns_ == 0 && dt > 0) {
      imu_first_dts_.push_back(dt);
      if (imu_first_dts_.size() == kImuPeriodSamples) {
        std::nth_element(imu_first_dts_.begin(), imu_first_dts_.begin() + kImuPeriodSamples / 2,
                         imu_first_dts_.end());
        imu_period_ns_ = imu_first_dts_[kImuPeriodSamples / 2];
      }
    }
    if (imu_period_ns_ > 0 &&
        static_cast<double>(dt) > opt_.imu_gap_periods * static_cast<double>(imu_period_ns_)) {
      ++stats_.imu_gaps;
    }
  }
  imu_.push_back(s);
  imu_last_t_ = s.t_ns;
  imu_max_t_ = imu_any_ ? std::max(imu_max_t_, s.t_ns) : s.t_ns;
  imu_any_ = true;
}

void Packetizer::add_pose(const PoseStamped& p) {
  if (p.t_ns <= last_ref_) return;  // before the current packet: not ground truth of any packet
  auto it = std::upper_bound(gt_.begin(), gt_.end(), p.t_ns,
                             [](TimeNs t, const PoseStamped& x) { return t < x.t_ns; });
  gt_.insert(it, p);
}

std::optional<TimeNs> Packetizer::next_boundary() const {
  if (!started_) return std::nullopt;
  if (opt_.follow_left_messages) {
    if (!left_boundaries_.empty()) return left_boundaries_.front();
    if (!finished_) return std::nullopt;
    TimeNs t = kMinTime;
    if (left_.size() > 0) t = std::max(t, left_.buf.back().t_ns);
    if (right_.size() > 0) t = std::max(t, right_.buf.back().t_ns);
    if (t == kMinTime) return std::nullopt;
    return t;
  }
  const double period_ns = 1e9 / opt_.packet_rate_hz;
  return t_start_ + static_cast<TimeNs>(std::llround(static_cast<double>(k_ + 1) * period_ns));
}

void Packetizer::finish() {
  finished_ = true;
  // Right events without any left one: anchor the grid to them rather than never cut them.
  if (!started_ && right_.size() > 0) {
    started_ = true;
    t_start_ = right_.buf[right_.head].t_ns - 1;
  }
}

bool Packetizer::done() const {
  return finished_ && left_.size() == 0 && right_.size() == 0 && left_boundaries_.empty();
}

bool Packetizer::ready() const {
  if (done()) return false;
  const auto T = next_boundary();
  if (!T) return false;
  if (finished_) return true;
  if (left_.any && left_.max_t >= *T + lookahead_ns_) return true;
  bool ok = left_.any && left_.max_t >= *T + window_ns_;
  if (has_right_) ok = ok && right_.any && right_.max_t >= *T + window_ns_;
  if (has_imu_) ok = ok && imu_any_ && imu_max_t_ >= *T;
  return ok;
}

void Packetizer::take(EventStream& s, TimeNs t_ref, EventArray& out) {
  const auto first = s.buf.begin() + static_cast<std::ptrdiff_t>(s.head);
  const auto last = std::upper_bound(first, s.buf.end(), t_ref,
                                     [](TimeNs t, const Event& e) { return t < e.t_ns; });
  out.assign(first, last);
  s.head = static_cast<std::size_t>(last - s.buf.begin());
  if (s.head == s.buf.size()) {
    s.buf.clear();
    s.head = 0;
  } else if (s.head * 2 >= s.buf.size()) {
    s.buf.erase(s.buf.begin(), s.buf.begin() + static_cast<std::ptrdiff_t>(s.head));
    s.head = 0;
  }
}

std::optional<StereoEventPacket> Packetizer::next() {
  if (!ready()) return std::nullopt;
  skip_gap();
  const TimeNs T = *next_boundary();
  StereoEventPacket p;
  p.t_ref_ns = T;
  take(left_, T, p.left);
  take(right_, T, p.right);
  while (!imu_.empty() && imu_.front().t_ns <= T) {
    p.imu.push_back(imu_.front());
    imu_.pop_front();
  }
  while (!gt_.empty() && gt_.front().t_ns <= T) {
    p.ground_truth.push_back(gt_.front());
    gt_.pop_front();
  }
  last_ref_ = T;
  if (opt_.follow_left_messages) {
    while (!left_boundaries_.empty() && left_boundaries_.front() <= T) left_boundaries_.pop_front();
  } else {
    ++k_;
  }
  ++stats_.packets;
  stats_.events_left += p.left.size();
  stats_.events_right += p.right.size();
  stats_.imu_samples += p.imu.size();
  stats_.poses += p.ground_truth.size();
  return p;
}

void Packetizer::skip_gap() {
  if (opt_.follow_left_messages) return;
  TimeNs earliest = std::numeric_limits<TimeNs>::max();
  if (left_.size() > 0) earliest = std::min(earliest, left_.buf[left_.head].t_ns);
  if (right_.size() > 0) earliest = std::min(earliest, right_.buf[right_.head].t_ns);
  if (!imu_.empty()) earliest = std::min(earliest, imu_.front().t_ns);
  const TimeNs T = *next_boundary();
  if (earliest == std::numeric_limits<TimeNs>::max() ||
      earliest <= T + from_ms(opt_.max_empty_gap_ms)) {
    return;
  }
  // Jump to the last boundary before the earliest pending datum.
  const double period_ns = 1e9 / opt_.packet_rate_hz;
  const auto k =
      static_cast<std::int64_t>(std::floor(static_cast<double>(earliest - t_start_) / period_ns));
  if (k - 1 > k_) {
    k_ = k - 1;
    ++stats_.skipped_gaps;
  }
}

std::size_t Packetizer::buffered_events() const { return left_.size() + right_.size(); }

}  // namespace aquaev::io
