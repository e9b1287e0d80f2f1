#pragma once
/// @file node_params.hpp
/// What the three nodes share to read their private parameters.

#include <ros/console.h>
#include <ros/init.h>
#include <ros/node_handle.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <thread>

#include <string>

namespace frdac::ros1 {

/// The parameter `name` of `nh`, or `fallback` when it is not set (or has another type).
template <class T>
T param(const ros::NodeHandle& nh, const std::string& name, const T& fallback) {
  T v;
  return nh.getParam(name, v) ? v : fallback;
}

/// The simulated world a mock node stands in: the study config (empty = the defaults), the
/// scenario and the run (~study_config, ~scenario, ~run), as every node of one launch reads them.
struct WorldParams {
  std::string study_config;
  std::string scenario;
  int run = 1;
};
inline WorldParams world_params(const ros::NodeHandle& nh, const std::string& default_scenario) {
  return {param<std::string>(nh, "study_config", ""), param<std::string>(nh, "scenario", default_scenario),
          param<int>(nh, "run", 1)};
}

/// A simulated part of the world (SimArm, SimMaster, SimScene) built from the node's world
/// parameters; null after a ROS_FATAL naming `node` and the reason when it cannot be built.
template <class Part>
std::unique_ptr<Part> make_world_part(const ros::NodeHandle& nh, const char* node, const std::string& default_scenario) {
  const WorldParams w = world_params(nh, default_scenario);
  try {
    return std::make_unique<Part>(w.study_config, w.scenario, w.run);
  } catch (const std::exception& e) {
    ROS_FATAL("%s: %s", node, e.what());
    return nullptr;
  }
}

/// Calls tick(k), k = 0, 1, ..., every `period` s of wall time while ROS runs. A backlog of more
/// than 50 periods (the process was stalled) is dropped, not caught up.
template <class Tick>
void run_at_fixed_rate(double period, Tick&& tick) {
  using Clock = std::chrono::steady_clock;
  const auto dt = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
  auto deadline = Clock::now();
  for (std::uint64_t k = 0; ros::ok(); ++k) {
    deadline += dt;
    if (const auto now = Clock::now(); now > deadline + 50 * dt) deadline = now;
    std::this_thread::sleep_until(deadline);
    tick(k);
  }
}

/// Every node's main: line-buffered stdout (log lines stay whole when redirected to a file),
/// ros::init as `name`, then Node's init() and run(); exit code 1 when init() fails.
template <class Node>
int node_main(int argc, char** argv, const char* name) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  ros::init(argc, argv, name);
  Node node;
  if (!node.init()) return 1;
  node.run();
  return 0;
}

}  // namespace frdac::ros1
