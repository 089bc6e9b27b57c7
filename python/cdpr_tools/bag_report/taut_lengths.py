"""dL0 of each cable against the IK of the cables that hold B, from the package's own
kinematics tool (the controller's cable model): batched JSON-lines requests."""
import json
import subprocess


class TautLengths:
    """Unstrained length of each cable if it were taut at B (IK of a triplet holding it), from
    the package's kinematics tool: dL0 = L0 - that length. Requests go in batches (one round
    trip per batch, not per sample); a tool that dies leaves NaN, never an exception."""

    BATCH = 64

    def __init__(self, tool, geometry):
        self.proc = subprocess.Popen([tool, "--config", geometry], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        self.pending = []
        self.failed = False

    def queue(self, b, mass_kg, free_length, slack_cable, done):
        """done(extra[4]) is called when the batch is answered (at the latest by flush())."""
        self.pending.append(((b[0], b[1], b[2]), mass_kg, tuple(free_length), slack_cable, done))
        if len(self.pending) >= self.BATCH:
            self.flush()

    def flush(self):
        pending, self.pending = self.pending, []
        answers = [{}] * len(pending)
        if pending and not self.failed:
            try:
                self.proc.stdin.write("".join(json.dumps({"op": "ik", "pose": list(p[0]), "mass": p[1]}) + "\n"
                                              for p in pending))
                self.proc.stdin.flush()
                answers = [json.loads(self.proc.stdout.readline() or "{}") for _ in pending]
            except (OSError, ValueError):
                self.failed = True
        for (_, _, free_length, slack_cable, done), answer in zip(pending, answers):
            done(self._extra(answer.get("solutions") or [], free_length, slack_cable))

    @staticmethod
    def _extra(solutions, free_length, slack_cable):
        out = [float("nan")] * 4
        for cable in range(4):
            # The slack cable against any triplet that holds it; a taut one against the triplet
            # without the slack cable (the one the machine is on).
            for sol in solutions:
                taut = sol["taut"]
                if cable in taut and (cable == slack_cable or slack_cable not in taut):
                    out[cable] = free_length[cable] - sol["L0"][taut.index(cable)]
                    break
        return out

    def close(self):
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=5)
        except Exception:  # noqa: BLE001 - the process may be gone already
            self.proc.kill()
