#!/usr/bin/python3
"""TEST FIXTURE, never shipped as a steering input: stands in for the wall localiser and the
height estimator in the kinematics/slack_detector rostests.

For every scan of lidar_north (x, y) and lidar_vertical (z) that has returns, it publishes
the simulator's TRUE position of B at the scan's stamp plus the lidar's datasheet noise
(2 mm, 1-sigma) on /cdpr/lidar_pose (PoseWithCovarianceStamped, yaw = true drum yaw) and
/cdpr/lidar_height (HeightEstimate). A blacked-out lidar (all ranges inf, sim/inject_fault
lidar_blackout) gives no fix, as the real localiser would give none.
"""
import bisect
import math
import random

import rospy
from cdpr_printer.msg import HeightEstimate, SimTruth
from geometry_msgs.msg import PoseWithCovarianceStamped
from sensor_msgs.msg import LaserScan


class LidarFixFixture:
    def __init__(self):
        self.sigma = rospy.get_param("~sigma", 0.002)
        self.min_returns = rospy.get_param("~min_returns", 50)
        random.seed(rospy.get_param("~seed", 1))
        self.stamps = []
        self.truths = []
        self.pose_pub = rospy.Publisher("cdpr/lidar_pose", PoseWithCovarianceStamped, queue_size=5)
        self.height_pub = rospy.Publisher("cdpr/lidar_height", HeightEstimate, queue_size=5)
        rospy.Subscriber("sim/truth", SimTruth, self.on_truth, queue_size=200)
        rospy.Subscriber("lidar_north/scan", LaserScan, self.on_north, queue_size=5)
        rospy.Subscriber("lidar_vertical/scan", LaserScan, self.on_vertical, queue_size=5)

    def on_truth(self, msg):
        t = msg.header.stamp.to_sec()
        if self.stamps and t <= self.stamps[-1]:
            return
        self.stamps.append(t)
        self.truths.append(msg)
        if len(self.stamps) > 600:  # 6 s at 100 Hz: a scan is published ~1 s after its stamp
            del self.stamps[:100]
            del self.truths[:100]

    def truth_at(self, t):
        i = bisect.bisect_left(self.stamps, t)
        if not self.stamps or i >= len(self.stamps) or (i == 0 and self.stamps[0] > t + 0.011):
            return None
        return self.truths[i]

    @staticmethod
    def returns(scan):
        return sum(1 for r in scan.ranges if math.isfinite(r) and r > 0.0)

    def on_north(self, scan):
        truth = self.truth_at(scan.header.stamp.to_sec())
        if truth is None or self.returns(scan) < self.min_returns:
            return
        out = PoseWithCovarianceStamped()
        out.header.stamp = truth.header.stamp
        out.header.frame_id = "world"
        out.pose.pose.position.x = truth.b.x + random.gauss(0.0, self.sigma)
        out.pose.pose.position.y = truth.b.y + random.gauss(0.0, self.sigma)
        out.pose.pose.position.z = truth.b.z
        q = truth.drum_orientation
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        out.pose.pose.orientation.z = math.sin(0.5 * yaw)
        out.pose.pose.orientation.w = math.cos(0.5 * yaw)
        cov = [0.0] * 36
        cov[0] = cov[7] = self.sigma ** 2
        cov[14] = 1e6  # z is not measured by the horizontal lidars
        cov[35] = (0.2 * math.pi / 180.0) ** 2
        out.pose.covariance = cov
        self.pose_pub.publish(out)

    def on_vertical(self, scan):
        truth = self.truth_at(scan.header.stamp.to_sec())
        if truth is None or self.returns(scan) < self.min_returns:
            return
        out = HeightEstimate()
        out.header.stamp = truth.header.stamp
        out.header.frame_id = "world"
        out.height_m = truth.b.z + random.gauss(0.0, self.sigma)
        out.variance_m2 = self.sigma ** 2
        out.points_used = 5
        out.valid = True
        out.text = "test fixture: truth + noise"
        self.height_pub.publish(out)


if __name__ == "__main__":
    rospy.init_node("kinematics_lidar_fixture")
    LidarFixFixture()
    rospy.spin()
