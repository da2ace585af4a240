// formsim sim (internal): one simulated follower.
//
// formsim drives a simulated follower exactly as it would drive a robot
// outside the simulator: a FollowerComponent over the robot's
// CRobot2NavInterface (nav::SimulatedRobot), fed by the link(s) from the
// robot(s) it follows. The agent owns those pieces and its statistics.
#pragma once

#include <memory>
#include <vector>

#include "broadcast.h"
#include "formsim/follower/follower_component.h"
#include "formsim/nav/simulated_robot.h"
#include "formsim/sensors/link.h"
#include "metrics.h"

namespace formsim::sim::detail {

struct FollowerAgent {
  FollowerTarget target;  ///< robot, leader(s), slot
  std::unique_ptr<nav::SimulatedRobot> robot;
  std::unique_ptr<follower::FollowerComponent> component;
  std::unique_ptr<sensors::LeaderLink> link;   ///< from its leader
  std::unique_ptr<sensors::LeaderLink> link2;  ///< from leader2, if any
  std::vector<sensors::LinkMessage> inbox, inbox2;
  ErrorStats stats;

  /// One control period: the broadcasts due enter the links, every message
  /// arrived by t_s goes to the component, which steers the robot.
  follower::FollowerStep tick(double t_s, const Broadcasts& broadcasts,
                              const physics::GroundTruth& truth) {
    if (broadcasts.due()) {
      link->send(broadcasts.message(target.leader, t_s, truth));
      if (link2) link2->send(broadcasts.message(target.leader2, t_s, truth));
    }
    inbox.clear();
    link->receive(t_s, inbox);
    follower::Inbox second;
    if (link2) {
      inbox2.clear();
      link2->receive(t_s, inbox2);
      second = {inbox2.data(), inbox2.size()};
    }
    return component->step(t_s, {inbox.data(), inbox.size()}, second);
  }
};

}  // namespace formsim::sim::detail
