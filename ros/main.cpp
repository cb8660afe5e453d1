/// `aquaev_node`: the live ROS1 node (docs/ros.md). SIGINT / SIGTERM (or a shutdown request from
/// the master) stop it cleanly: it processes everything received, then writes the outputs.

#include <cstdio>
#include <exception>

#include <ros/ros.h>

#include "aquaev/core/error.hpp"

#include "node.hpp"
#include "signals.hpp"

int main(int argc, char** argv) {
  const sigset_t stop = aquaev::ros1::block_stop_signals();  // before ROS creates its threads

  ros::init(argc, argv, "aquaev", ros::init_options::NoSigintHandler);
  int code = 0;
  try {
    ros::NodeHandle nh, pnh("~");
    aquaev::ros1::Node node(nh, pnh);
    ros::AsyncSpinner spinner(1);
    node.start();
    spinner.start();
    while (ros::ok() && !node.failed() && !aquaev::ros1::stop_requested(stop)) {
    }
    spinner.stop();
    node.shutdown();
    // roscpp sends queued messages asynchronously and has no flush: give the last poses (those
    // of the packets processed during shutdown) time to reach the subscribers.
    ros::WallDuration(0.3).sleep();
    if (node.failed()) {
      ROS_FATAL("aquaev_node: error: %s", node.error().c_str());  // also to /rosout
      std::fprintf(stderr, "aquaev_node: error: %s\n", node.error().c_str());
      code = 2;
    }
  } catch (const aquaev::InputError& e) {
    // The node handles are gone (ROS has shut down, rosconsole is silent): stderr.
    std::fprintf(stderr, "aquaev_node: error: %s\n", e.what());
    code = 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aquaev_node: internal error: %s\n", e.what());
    code = 1;
  }
  ros::shutdown();
  return code;
}
