"""Runs a campaign's cases on Dask distributed: a LocalCluster on this machine, or any cluster
given its scheduler's address. Each case is one cdpr_simulate process on a worker, its JSON
summary sent back to this process, which alone writes the results (DIR/results.sqlite): a
case is done once recorded, so a resumed campaign skips it. A case whose worker died, timed
out, or ended without a summary is run once more, then recorded as failed with the reason."""
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ATTEMPTS = 2  # the first and one re-run


class Interrupted(BaseException):
    """SIGINT or SIGTERM reached the campaign. A BaseException, like KeyboardInterrupt: the
    handler raises it wherever the main thread is, and no `except Exception` on the way (a
    trajectory that does not load, a scheduler already gone) may swallow it."""


def find_simulate(explicit=None):
    """cdpr_simulate: the campaign's `simulate`, $CDPR_SIMULATE, this tree's build, the PATH."""
    candidates = [explicit, os.environ.get("CDPR_SIMULATE"),
                  os.path.join(ROOT, "build", "devel", "lib", "cdpr_printer", "cdpr_simulate"),
                  shutil.which("cdpr_simulate")]
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.abspath(c)
    return None


def _die_with_parent():
    """In the child: SIGTERM when the worker that started it dies (a killed worker leaves no
    simulation running on)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def run_case(simulate, arguments, timeout_s):
    """On a worker: one cdpr_simulate run. Returns its exit status, its JSON summary (None when
    it wrote none), the end of its stderr, the wall times and which worker ran it."""
    import json
    try:
        from distributed import get_worker
        worker = get_worker().address
    except (ImportError, ValueError):
        worker = "local"
    worker = "%s (%s pid %d)" % (worker, socket.gethostname(), os.getpid())
    handle, summary_path = tempfile.mkstemp(prefix="cdpr_case_", suffix=".json")
    os.close(handle)
    os.remove(summary_path)
    args = [a if a != "{summary}" else summary_path for a in arguments]
    start = time.time()
    timed_out = False
    with tempfile.TemporaryFile() as err:
        process = subprocess.Popen([simulate] + args, stdout=subprocess.DEVNULL, stderr=err,
                                   stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent)
        try:
            status = process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            timed_out = True
            process.send_signal(signal.SIGTERM)  # it writes its summary and ends
            try:
                status = process.wait(timeout=30.0)
            except subprocess.TimeoutExpired:
                process.kill()
                status = process.wait()
        err.seek(0, os.SEEK_END)
        err.seek(max(0, err.tell() - 2000))
        stderr_tail = err.read().decode("utf-8", "replace")
    end = time.time()
    summary = None
    try:
        with open(summary_path) as stream:
            summary = json.load(stream)
    except (OSError, ValueError):
        pass
    finally:
        if os.path.exists(summary_path):
            os.remove(summary_path)
    return {"status": status, "summary": summary, "stderr": stderr_tail, "timed_out": timed_out,
            "start": start, "end": end, "worker": worker}


def _outcome(result, timeout_s):
    """(status for the store or None to retry, reason) of one attempt's result."""
    if result["timed_out"]:
        return None, "timed out after %g s" % timeout_s
    if result["summary"] is None:
        tail = result["stderr"].strip().splitlines()
        return None, "exit status %d without a summary%s" % (
            result["status"], (": " + tail[-1][:300]) if tail else "")
    if result["status"] not in (0, 1):
        return None, "exit status %d: %s" % (result["status"],
                                              result["summary"].get("error") or "")
    return "done", ""


def _case_timeout(case, campaign):
    if campaign.timeout_s is not None:
        return float(campaign.timeout_s)
    try:
        from . import trajectory
        t = trajectory.load(case.trajectory)
        layers = case.layers if case.layers > 0 else t["layers"]
        return campaign.default_timeout_s_for(t["curve"].length(2000) * layers, t["speed"])
    except Exception:  # a file the simulator refuses fails fast anyway
        return campaign.default_timeout_s()


def _set_allowed_failures(value, dask_scheduler=None):
    """On the scheduler: how often a task may be on a dying worker before it errs (the campaign
    re-runs a case itself, once)."""
    old = dask_scheduler.allowed_failures
    dask_scheduler.allowed_failures = value
    return old


def start_cluster(workers):
    """A LocalCluster of `workers` single-threaded worker processes, no dashboard."""
    import dask
    from distributed import Client, LocalCluster
    # One task per worker thread, no queue on the worker: a worker that dies takes only the
    # case it was running with it.
    dask.config.set({"distributed.scheduler.allowed-failures": 0,
                     "distributed.scheduler.worker-saturation": 1.0})
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, scheduler_port=0)
    return cluster, Client(cluster)


class Runner:
    """Submits the cases not recorded yet and records each as it ends."""

    def __init__(self, campaign, store, client, simulate, report=print, progress=None):
        # run_case travels by value: the workers of another machine need cdpr_simulate and the
        # trajectory files, not this Python package.
        import cloudpickle
        cloudpickle.register_pickle_by_value(sys.modules[__name__])
        self.campaign = campaign
        self.store = store
        self.client = client
        self.simulate = simulate
        self.report = report
        self.progress = progress
        self.timings = []  # (case, submitted, result) of the attempts that ran
        self.counts = {"done": 0, "failed": 0, "retried": 0}
        self.cases_s = None  # from the first submission to the last result
        self.workers = 0  # the most workers seen

    def _submit(self, case, attempt):
        timeout_s = _case_timeout(case, self.campaign)
        future = self.client.submit(run_case, self.simulate, case.arguments("{summary}"),
                                    timeout_s, key="cdpr-case-%s-%d" % (case.case_id, attempt),
                                    pure=False, retries=0)
        return future, (case, attempt, timeout_s, time.time())

    def _slots(self):
        """Cases to keep in flight: one per worker thread (a worker holds no queue of cases, so
        a worker that dies takes only the case it was running with it)."""
        workers = self.client.scheduler_info().get("workers", {})
        self.workers = max(self.workers, len(workers))
        return max(1, sum(w.get("nthreads", 1) for w in workers.values()))

    def run(self):
        from collections import deque

        from distributed import as_completed
        done = self.store.done_ids()
        queue = deque((c, 1) for c in self.campaign.cases if c.case_id not in done)
        total = len(queue)
        old_failures = self.client.run_on_scheduler(_set_allowed_failures, 0)
        pending = {}  # key -> (future, (case, attempt, timeout, submitted))
        futures = as_completed()

        def fill():
            slots = self._slots()
            while queue and len(pending) < slots:
                future, info = self._submit(*queue.popleft())
                pending[future.key] = (future, info)
                futures.add(future)

        first = time.monotonic()
        try:
            fill()
            while pending:
                future = next(futures)
                case, attempt, timeout_s, submitted = pending.pop(future.key)[1]
                if self._finish(future, case, attempt, timeout_s, submitted):
                    queue.appendleft((case, attempt + 1))
                fill()
            self.cases_s = time.monotonic() - first
        except (Interrupted, KeyboardInterrupt):
            for _, (case, attempt, _, submitted) in pending.values():
                self.store.add_attempt(case, attempt, "interrupted", "the campaign was stopped",
                                       None, time.time() - submitted)
            self.client.cancel([f for f, _ in pending.values()])
            raise Interrupted()
        finally:
            try:
                self.client.run_on_scheduler(_set_allowed_failures, old_failures)
            except Exception:  # the scheduler is gone with an interrupted LocalCluster
                pass
        return total

    def _finish(self, future, case, attempt, timeout_s, submitted):
        """Records one attempt; True when the case is to run again."""
        if future.status != "finished":
            from distributed import KilledWorker
            error = future.exception() if future.status == "error" else future.status
            what = "worker died" if isinstance(error, KilledWorker) else "error on the worker"
            status, reason, result = None, "%s: %s" % (what, " ".join(str(error).split())[:300]), None
        else:
            result = future.result()
            status, reason = _outcome(result, timeout_s)
            self.timings.append((case, submitted, result, time.time()))
        worker = result["worker"] if result else None
        wall = result["end"] - result["start"] if result else time.time() - submitted
        self.store.add_attempt(case, attempt, status or "failed", reason, worker, wall)
        future.release()
        if status is None and attempt < ATTEMPTS:
            self.counts["retried"] += 1
            self.report("case %s: %s: running it once more" % (case.label(), reason))
            return True
        summary = result["summary"] if result else None
        self.store.add_case(self.campaign, case, status or "failed", reason, attempt, wall, worker,
                            summary)
        self.counts[status or "failed"] += 1
        if self.progress:
            self.progress.update()
        text = "failed: " + reason if status is None else "%s, tracking max %s mm, %.1f s" % (
            summary.get("result"), _fmt((summary.get("tracking") or {}).get("max_mm")), wall)
        self.report("case %s: %s" % (case.label(), text))
        return False

    def overhead_s(self):
        """Mean time per case the scheduler adds: from submission (or the worker's previous
        case) to the start on the worker, plus from the end to the result here."""
        by_worker = {}
        for case, submitted, result, received in sorted(self.timings, key=lambda t: t[2]["start"]):
            by_worker.setdefault(result["worker"], []).append((submitted, result, received))
        total, n = 0.0, 0
        for runs in by_worker.values():
            free = None
            for submitted, result, received in runs:
                ready = submitted if free is None else max(submitted, free)
                total += max(0.0, result["start"] - ready) + max(0.0, received - result["end"])
                free = result["end"]
                n += 1
        return total / n if n else None


def _fmt(value):
    return "%.2f" % value if isinstance(value, (int, float)) else "-"


def install_interrupts():
    """SIGTERM as SIGINT: the campaign stops, records what is running as interrupted, writes
    its results and report."""
    def handler(signum, frame):
        raise Interrupted()
    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)
