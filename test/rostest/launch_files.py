#!/usr/bin/python3
"""Every launch file of the package loads with roslaunch's XML loader (args resolved), its
nodes exist, and the machine, replay and recording launches say what they must."""
import os
import shlex
import sys
import unittest

import rospkg
import roslaunch.config
import roslaunch.core
import roslaunch.rlutil
import roslaunch.xmlloader
import roslib.packages
import rostest

PKG = "cdpr_printer"
LAUNCH_DIR = os.path.join(rospkg.RosPack().get_path(PKG), "launch")

# What a bag of the printer must hold (sim adds /sim/truth).
RECORDED = [
    "/cdpr/state", "/cdpr/lidar_pose", "/cdpr/slack", "/cdpr/controller_status",
    "/winch/command", "/winch/state", "/drum/cable_accel", "/drum/imu",
    "/lidar_north/scan", "/lidar_south/scan", "/lidar_vertical/scan", "/tf",
    "/cdpr/attendant_actions",
]
DRUM_TOPICS = {
    "lidar_north": "/lidar_north/scan",
    "lidar_south": "/lidar_south/scan",
    "lidar_vertical": "/lidar_vertical/scan",
    "drum_imu": "/drum/imu",
}


def load(name, *args):
    """The launch file's configuration for `args` ("name:=value"), as roslaunch builds it."""
    config = roslaunch.config.ROSLaunchConfig()
    loader = roslaunch.xmlloader.XmlLoader()
    loader.ignore_unset_args = False  # as roslaunch sets it
    loader.load(os.path.join(LAUNCH_DIR, name), config, argv=["roslaunch"] + list(args),
                verbose=False)
    # Not config.assign_machines(): it resolves the drum computer's address, absent here.
    return config


def nodes_by_name(config):
    return {n.name: n for n in config.nodes}


def params(config):
    return {k: p.value for k, p in config.params.items()}


class LaunchFiles(unittest.TestCase):
    def assertExecutablesExist(self, config, skip_packages=()):
        rospack = rospkg.RosPack()
        for n in config.nodes + config.tests:
            if n.package in skip_packages:
                continue
            found = roslib.packages.find_node(n.package, n.type, rospack=rospack)
            self.assertTrue(found, "node %s: no executable %s/%s" % (n.name, n.package, n.type))

    def test_every_launch_file_passes_roslaunch_check(self):
        # Package dependencies, packages and executables of the nodes, with default args;
        # exhibition.launch's drum drivers are checked below with their args.
        names = sorted(f for f in os.listdir(LAUNCH_DIR) if f.endswith(".launch"))
        self.assertIn("exhibition.launch", names)
        self.assertIn("replay.launch", names)
        for name in names:
            if name == "exhibition.launch":
                continue
            # record.launch and replay.launch have a required arg (output, bag).
            error = roslaunch.rlutil.check_roslaunch(os.path.join(LAUNCH_DIR, name),
                                                     ignore_unset_args=True)
            self.assertFalse(error, "%s: %s" % (name, error))

    def test_exhibition_runs_the_machine_on_can0_and_waits_for_the_operator(self):
        config = load("exhibition.launch")
        nodes = nodes_by_name(config)
        p = params(config)
        for name in ["winch_driver", "wall_localizer", "height_estimator", "slack_detector",
                     "kinematics", "velocity_controller", "visualizer", "rviz", "record",
                     "attendant_web"]:
            self.assertIn(name, nodes)
            self.assertIsNone(nodes[name].machine_name, name + " runs on the main computer")
        self.assertEqual(p["/winch_driver/bus"], "socketcan://can0")
        self.assertEqual(float(p["/winch_driver/time_scale"]), 1.0)
        self.assertFalse(p["/winch_driver/enable_on_start"])
        self.assertFalse(p["/wall_localizer/unattended"])
        self.assertNotIn("/wall_localizer/unattended_x", p)
        self.assertFalse(p["/use_sim_time"])
        self.assertEqual(float(p["/velocity_controller/time_scale"]), 1.0)
        self.assertEqual(p["/velocity_controller/refill_service"], "")
        # The attendants' page: on this computer only unless told, its actions beside the bags.
        self.assertEqual(p["/attendant_web/bind"], "127.0.0.1")
        self.assertEqual(p["/attendant_web/certificate"], "")
        self.assertFalse(p["/attendant_web/public_view"])
        self.assertTrue(p["/attendant_web/action_log"].endswith("cdpr_exhibition_attendant_actions.log"))
        # Everything of the printer except the drum drivers exists here.
        self.assertExecutablesExist(config, skip_packages=("rplidar_ros", "xsens_driver"))

    def test_exhibition_drum_drivers_on_the_drum_computer_under_our_topic_names(self):
        config = load("exhibition.launch", "drum_address:=10.0.0.7", "drum_user:=printer",
                      "drum_env_loader:=/opt/cdpr/env.sh", "lidar_south_port:=/dev/ttyUSB1",
                      "imu_pkg:=some_imu", "imu_type:=some_imu_node", "imu_topic:=data")
        nodes = nodes_by_name(config)
        machine = config.machines["drum"]
        self.assertEqual(machine.address, "10.0.0.7")
        self.assertEqual(machine.user, "printer")
        self.assertEqual(machine.env_loader, "/opt/cdpr/env.sh")
        for name, topic in DRUM_TOPICS.items():
            self.assertIn(name, nodes)
            node = nodes[name]
            self.assertEqual(node.machine_name, "drum", name)
            self.assertIn(topic, [r[1] for r in node.remap_args], name)
        for lidar in ["lidar_north", "lidar_south", "lidar_vertical"]:
            self.assertEqual((nodes[lidar].package, nodes[lidar].type), ("rplidar_ros", "rplidarNode"))
            self.assertIn(["scan", DRUM_TOPICS[lidar]], [list(r) for r in nodes[lidar].remap_args])
            # Scans in the frames the visualizer broadcasts on the drum.
            self.assertEqual(params(config)["/%s/frame_id" % lidar], lidar)
        self.assertEqual(params(config)["/lidar_south/serial_port"], "/dev/ttyUSB1")
        self.assertEqual((nodes["drum_imu"].package, nodes["drum_imu"].type), ("some_imu", "some_imu_node"))
        self.assertIn(["data", "/drum/imu"], [list(r) for r in nodes["drum_imu"].remap_args])

    def test_exhibition_web_page_on_the_gallery_network_over_https(self):
        config = load("exhibition.launch", "web_bind:=0.0.0.0", "web_port:=8443",
                      "web_certificate:=/etc/cdpr/web.pem", "web_key:=/etc/cdpr/web.key",
                      "web_users:=/etc/cdpr/users")
        p = params(config)
        self.assertEqual((p["/attendant_web/bind"], int(p["/attendant_web/port"])), ("0.0.0.0", 8443))
        self.assertEqual(p["/attendant_web/certificate"], "/etc/cdpr/web.pem")
        self.assertEqual(p["/attendant_web/key"], "/etc/cdpr/web.key")
        self.assertEqual(p["/attendant_web/users_file"], "/etc/cdpr/users")

    def test_sim_serves_the_web_page_on_request(self):
        self.assertNotIn("attendant_web", nodes_by_name(load("sim.launch")))
        config = load("sim.launch", "web:=true", "web_port:=8123")
        node = nodes_by_name(config)["attendant_web"]
        self.assertEqual((node.package, node.type), ("cdpr_printer", "attendant_web"))
        p = params(config)
        self.assertEqual(p["/attendant_web/bind"], "127.0.0.1")
        self.assertEqual(int(p["/attendant_web/port"]), 8123)
        self.assertExecutablesExist(config)

    def test_exhibition_without_drum_drivers_recording_or_rviz(self):
        config = load("exhibition.launch", "lidars:=false", "imu:=false", "record:=false",
                      "rviz:=false", "web:=false")
        nodes = nodes_by_name(config)
        for name in list(DRUM_TOPICS) + ["record", "rviz", "attendant_web"]:
            self.assertNotIn(name, nodes)
        self.assertExecutablesExist(config)

    def test_exhibition_records_split_by_hour_without_ground_truth(self):
        config = load("exhibition.launch", "bag_prefix:=/data/cdpr/exhibition")
        record = nodes_by_name(config)["record"]
        self.assertEqual((record.package, record.type), ("rosbag", "record"))
        args = shlex.split(record.args)
        self.assertIn("--split", args)
        self.assertIn("--duration=1h", args)
        self.assertEqual(args[args.index("-o") + 1], "/data/cdpr/exhibition")
        for topic in RECORDED:
            self.assertIn(topic, args)
        self.assertNotIn("/sim/truth", args)
        self.assertNotIn("-O", args)

    def test_sim_and_demo_record_the_printer_and_the_ground_truth(self):
        for name in ["sim.launch", "demo.launch"]:
            config = load(name, "record:=true", "bag:=/tmp/x.bag")
            record = nodes_by_name(config)["record"]
            args = shlex.split(record.args)
            self.assertEqual(args[args.index("-O") + 1], "/tmp/x.bag", name)
            for topic in RECORDED + ["/sim/truth"]:
                self.assertIn(topic, args, name)
            self.assertNotIn("--split", args, name)
            self.assertNotIn("record", nodes_by_name(load(name)), name)

    def test_replay_plays_the_bag_on_its_clock_with_visualizer_and_rviz(self):
        config = load("replay.launch", "bag:=/tmp/a.bag /tmp/b.bag")
        nodes = nodes_by_name(config)
        self.assertTrue(params(config)["/use_sim_time"])
        play = nodes["playbag"]
        self.assertEqual((play.package, play.type), ("rosbag", "play"))
        args = shlex.split(play.args)
        self.assertIn("--clock", args)
        self.assertEqual(args[-2:], ["/tmp/a.bag", "/tmp/b.bag"])
        self.assertIn("visualizer", nodes)
        self.assertIn("-d", shlex.split(nodes["rviz"].args))
        self.assertNotIn("rviz", nodes_by_name(load("replay.launch", "bag:=/tmp/a.bag", "rviz:=false")))

    def test_a_missing_required_arg_or_a_typo_fails(self):
        # The loader is strict: this is what makes the checks above mean something.
        with self.assertRaises(roslaunch.core.RLException):
            load("replay.launch")
        with self.assertRaises((roslaunch.core.RLException, ValueError)):
            load("exhibition.launch", "lidars:=maybe")
        # A misspelt argument of an include (how sim and exhibition pass theirs to record).
        loader = roslaunch.xmlloader.XmlLoader()
        loader.ignore_unset_args = False
        with self.assertRaises(roslaunch.core.RLException):
            loader.load_string(
                '<launch><include file="$(find cdpr_printer)/launch/record.launch">'
                '<arg name="output" value="-O x.bag"/><arg name="extra_topic" value="/a"/>'
                '</include></launch>', roslaunch.config.ROSLaunchConfig(),
                verbose=False)


if __name__ == "__main__":
    rostest.rosrun(PKG, "launch_files", LaunchFiles, sys.argv)
