#!/usr/bin/python3
"""A second node publishing /cdpr/state: once the localiser has published ~after_fixes poses,
~count valid-looking states at B = (0, 0.3, 1.0), stamped ~stamp_ahead_s ahead of the clock,
at 100 Hz (half a second), then silence. The consumers must ignore them and say so."""
import rospy
from cdpr_printer.msg import CdprState
from geometry_msgs.msg import PoseWithCovarianceStamped


def main():
    rospy.init_node("stray_state_publisher")
    after = rospy.get_param("~after_fixes", 10)
    count = rospy.get_param("~count", 50)
    ahead = rospy.get_param("~stamp_ahead_s", 1000.0)
    fixes = [0]
    rospy.Subscriber("/cdpr/lidar_pose", PoseWithCovarianceStamped,
                     lambda _m: fixes.__setitem__(0, fixes[0] + 1))
    pub = rospy.Publisher("/cdpr/state", CdprState, queue_size=100)
    while not rospy.is_shutdown() and fixes[0] < after:
        rospy.sleep(0.05)
    rate = rospy.Rate(100)
    for _ in range(count):
        if rospy.is_shutdown():
            return
        msg = CdprState()
        msg.header.stamp = rospy.Time.now() + rospy.Duration(ahead)
        msg.header.frame_id = "world"
        msg.valid = True
        msg.b.x, msg.b.y, msg.b.z = 0.0, 0.3, 1.0
        pub.publish(msg)
        rate.sleep()
    rospy.loginfo("stray_state_publisher: %d states published", count)
    rospy.spin()


if __name__ == "__main__":
    main()
