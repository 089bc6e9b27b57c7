#!/usr/bin/python3
"""Does watching the attendants' page cost the controller anything, and how far behind the
controller is the page? Runs the simulated printer (sim.launch web:=true, its own master) and
alternates rounds without and with N WebSocket clients of the page (each reads and parses every
message, as the page does); a round that finds the machine stopped first recovers and
resumes it (a loaded computer can latch the simulated drives). Per round: the controller's state -> command latency (its
ControllerStatus.state_to_command_latency_s while moving: p50, p99, max), the attendant_web
process's CPU, and with clients how old the status on the page is when it arrives (the
WebSocket message's status against the same status on /cdpr/controller_status, wall clock).

    benchmark/attendant_web_load.py [--clients 20] [--seconds 40] [--rounds 2] [--speedup 2]
                                    [--client-niceness 0]

Needs the package built and sourced (build/devel/setup.bash)."""
import argparse
import asyncio
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np

def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def children(pid):
    out = []
    try:
        for task in os.listdir("/proc/%d/task" % pid):
            with open("/proc/%d/task/%s/children" % (pid, task)) as stream:
                for child in stream.read().split():
                    out.append(int(child))
                    out.extend(children(int(child)))
    except OSError:
        pass
    return out


def cpu_s(pid):
    with open("/proc/%d/stat" % pid) as stream:
        fields = stream.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Recorder:
    def __init__(self):
        import rospy
        from cdpr_printer.msg import ControllerStatus
        self.lock = threading.Lock()
        self.latency = []   # (wall_s, latency_s) while moving
        self.arrival = {}   # status stamp (s, 6 decimals) -> wall arrival
        self.phase = None
        self.phases = []    # (wall_s, state text)
        moving = (ControllerStatus.PHASE_MOVING_TO_START, ControllerStatus.PHASE_PRINTING,
                  ControllerStatus.PHASE_BETWEEN_LAYERS)

        def on_status(msg):
            now = time.time()
            with self.lock:
                self.phase = msg.phase
                self.phases.append((now, msg.state))
                self.arrival[round(msg.header.stamp.to_sec(), 6)] = now
                if msg.phase in moving and msg.state_to_command_latency_s > 0:
                    self.latency.append((now, msg.state_to_command_latency_s))
        rospy.Subscriber("/cdpr/controller_status", ControllerStatus, on_status, queue_size=200,
                         tcp_nodelay=True)

    def states(self, t0, t1):
        """The controller's states in the window: {state: share of its statuses}."""
        with self.lock:
            seen = [p for t, p in self.phases if t0 <= t < t1]
        return {p: round(seen.count(p) / len(seen), 2) for p in sorted(set(seen))} if seen else {}

    def latencies(self, t0, t1):
        with self.lock:
            return np.array([v for t, v in self.latency if t0 <= t < t1])


async def watch(url, clients, seconds):
    """N clients for `seconds`; [(status stamp, wall arrival)] of client 0's status messages."""
    import aiohttp
    arrivals, stop = [], time.time() + seconds

    async def client(k, session):
        async with session.ws_connect(url.replace("http", "ws", 1) + "ws") as ws:
            while time.time() < stop:
                try:
                    message = await ws.receive(timeout=max(0.1, stop - time.time()))
                except asyncio.TimeoutError:
                    break
                if message.type != aiohttp.WSMsgType.TEXT:
                    break
                data = json.loads(message.data)
                if k == 0 and data.get("type") == "status" and data.get("status_stamp"):
                    arrivals.append((data["status_stamp"], time.time()))
    async with aiohttp.ClientSession() as session:
        await asyncio.gather(*(client(k, session) for k in range(clients)))
    return arrivals


def watch_elsewhere(url, clients, seconds, niceness):
    """The clients in their own process at `niceness`: the page's browsers are on phones, not on
    the printer's computer; with 0 they compete with the printer as a local browser would."""
    out = subprocess.run(["nice", "-n", str(niceness), sys.executable, os.path.realpath(__file__),
                          "--clients-only", url, "--clients", str(clients), "--seconds", str(seconds)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def lags_of(arrivals, recorder):
    with recorder.lock:
        ros = [(recorder.arrival.get(round(stamp, 6)), t) for stamp, t in arrivals]
    return np.array([t - r for r, t in ros if r is not None])


def keep_printing(recorder, timeout_s=20.0):
    """A loaded computer can latch the simulated drives (a SYNC answered late): recover them
    and resume, as an attendant would, so that every round measures a moving controller."""
    import rospy
    from std_srvs.srv import Trigger
    if recorder.phase in (2, 3, 4):  # moving to the start, printing, between layers
        return True
    for name in ("/winch/recover", "/winch/enable", "/velocity_controller/resume"):
        try:
            rospy.wait_for_service(name, 5.0)
            rospy.ServiceProxy(name, Trigger)()
        except (rospy.ROSException, rospy.ServiceException):
            pass
        time.sleep(1.0)
    deadline = time.time() + timeout_s
    while recorder.phase not in (2, 3, 4) and time.time() < deadline:
        time.sleep(0.2)
    print("  (the simulated machine had stopped: recovered and resumed: %s)" % (recorder.phase in (2, 3, 4)))
    return recorder.phase in (2, 3, 4)


def stats(values, unit=1e3):
    if len(values) == 0:
        return "no samples"
    return "n %d, p50 %.3f, p99 %.3f, max %.3f ms" % (len(values), unit * np.percentile(values, 50),
                                                      unit * np.percentile(values, 99), unit * np.max(values))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--clients", type=int, default=20)
    parser.add_argument("--seconds", type=float, default=40.0)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--speedup", type=float, default=2.0)
    parser.add_argument("--client-niceness", type=int, default=0,
                        help="the clients' process niceness (19: as if the browsers were elsewhere)")
    parser.add_argument("--clients-only", metavar="URL", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.clients_only:
        print(json.dumps(asyncio.run(watch(args.clients_only, args.clients, args.seconds))))
        return 0
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port)
    os.environ["ROS_MASTER_URI"] = env["ROS_MASTER_URI"]
    launch = subprocess.Popen(
        ["roslaunch", "-p", str(port), "cdpr_printer", "sim.launch", "web:=true", "web_port:=0",
         "speedup:=%g" % args.speedup],  # the default trajectory: 146 layers, never finished here
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        import rospy
        rospy.init_node("attendant_web_load", anonymous=True)
        recorder = Recorder()
        deadline = time.time() + 60
        while (recorder.phase not in (2, 3, 4) or not rospy.has_param("/attendant_web/url")) \
                and time.time() < deadline:
            time.sleep(0.5)
        if not keep_printing(recorder) or not rospy.has_param("/attendant_web/url"):
            print("the simulated printer does not move (phase %s) or the page is not up" % recorder.phase)
            return 1
        url = rospy.get_param("/attendant_web/url")
        web = [p for p in children(launch.pid) if "attendant_web" in open("/proc/%d/cmdline" % p).read()][0]
        print("moving; page %s (pid %d); %d rounds of %.0f s, %d clients at niceness %d, speedup %g" % (
            url, web, args.rounds, args.seconds, args.clients, args.client_niceness, args.speedup))
        windows = {0: [], args.clients: []}
        all_lags = []
        for r in range(args.rounds):
            for clients in (0, args.clients):
                keep_printing(recorder)
                t0, c0 = time.time(), cpu_s(web)
                if clients:
                    lags = lags_of(watch_elsewhere(url, clients, args.seconds, args.client_niceness), recorder)
                else:
                    time.sleep(args.seconds)
                t1, c1 = time.time(), cpu_s(web)
                windows[clients].append((t0, t1))
                if clients:
                    all_lags.extend(lags)
                line = "round %d, %2d clients: controller latency %s; attendant_web CPU %.1f %%" % (
                    r + 1, clients, stats(recorder.latencies(t0, t1)), 100.0 * (c1 - c0) / (t1 - t0))
                if clients:
                    line += "; page behind the topic: %s" % stats(lags)
                line += "; controller %s" % recorder.states(t0, t1)
                print(line, flush=True)
        for clients, spans in windows.items():
            values = np.concatenate([recorder.latencies(t0, t1) for t0, t1 in spans])
            print("all rounds, %2d clients: controller latency %s" % (clients, stats(values)))
        print("all rounds: page behind the topic: %s" % stats(np.array(all_lags)))
    finally:
        os.killpg(launch.pid, signal.SIGINT)
        launch.wait(30)


if __name__ == "__main__":
    sys.exit(main())
