#pragma once
/// \file Ground-truth feature tracks of a simulated sequence: floor points projected into both
/// cameras with Gaussian pixel noise, each tracked for a random number of frames. Running the
/// back end on them separates its error from the front end's (`aquaev bench backend`).

#include <cstdint>
#include <map>
#include <random>

#include <Eigen/Core>

#include "aquaev/core/frame_tracks.hpp"
#include "aquaev/sim/simulator.hpp"

namespace aquaev::sim {

struct IdealTrackOptions {
  int features = 150;           ///< tracks kept alive per frame
  double pixel_noise_px = 0.3;  ///< standard deviation of the noise on every pixel [px]
  int min_track_frames = 20;    ///< a track lives a uniform number of frames in [min, max]
  int max_track_frames = 80;
  double border_px = 8.0;  ///< tracks end when they come this close to the image border
  std::uint32_t seed = 1;
};

/// Makes the FrameTracks the front end would hand the back end if its tracks were exact up to
/// white pixel noise. Track lifetimes are random so that tracks do not all end together.
class IdealTracker {
 public:
  IdealTracker(const Simulator& simulator, IdealTrackOptions options);
  /// Tracks at time t (call with increasing t).
  FrameTracks track(TimeNs t_ns);

 private:
  struct Track {
    Eigen::Vector3d p_w;
    int age = 0;
    int life = 0;
  };
  const Simulator& sim_;
  IdealTrackOptions opt_;
  std::mt19937 rng_;
  std::map<std::uint64_t, Track> tracks_;
  std::uint64_t next_id_ = 0;
};

}  // namespace aquaev::sim
