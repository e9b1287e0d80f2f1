#pragma once
/// @file node_params.hpp
/// What the three nodes share to read their private parameters.

#include <ros/node_handle.h>

#include <string>

namespace frdac::ros1 {

/// The parameter `name` of `nh`, or `fallback` when it is not set (or has another type).
template <class T>
T param(const ros::NodeHandle& nh, const std::string& name, const T& fallback) {
  T v;
  return nh.getParam(name, v) ? v : fallback;
}

}  // namespace frdac::ros1
