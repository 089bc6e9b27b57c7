"""Writing the calibrated geometry: the output is replaced only by a file the core's loader
has read back. The new text goes to a temporary file beside the target, the core reads that
file, and only then does it take the target's place (one rename: a reader sees the old file
or the new one, never half of one). A symlink is written through (the file it points to is
replaced, the link stays); the replaced file's permissions are kept."""
import os
import stat
import subprocess
import tempfile

from .yaml_input import CalibrationError

CORE_TIMEOUT_S = 60.0


class NotReadBack(Exception):
    """The core refused the result, or no core was found to read it: nothing was written."""


def _kind(mode):
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a named pipe"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def output_target(path):
    """The regular file that `-o path` replaces (the file itself, or where its symlinks lead),
    checked before anything is computed: CalibrationError (one line, exit 2) otherwise."""
    target = os.path.realpath(path)
    if os.path.islink(target):
        raise CalibrationError("-o %s: a symlink that leads nowhere (a loop)" % path)
    shown = path if target == os.path.abspath(path) else "%s (-> %s)" % (path, target)
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as error:
        raise CalibrationError("-o %s: %s" % (shown, error.strerror))
    if mode is not None and not stat.S_ISREG(mode):
        raise CalibrationError("-o %s: %s, not a geometry file" % (shown, _kind(mode)))
    directory = os.path.dirname(target)
    if not os.path.isdir(directory):
        raise CalibrationError("-o %s: no directory %s" % (shown, directory))
    if not os.access(directory, os.W_OK | os.X_OK):
        raise CalibrationError("-o %s: cannot write in %s" % (shown, directory))
    return target


def core_refusal(tool, path):
    """None when the core's loader reads the geometry file, else its reason (one line)."""
    try:
        run = subprocess.run([tool, "--config", path], input="", capture_output=True, text=True,
                             timeout=CORE_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return "%s did not answer within %.0f s" % (tool, CORE_TIMEOUT_S)
    except OSError as error:
        return "%s cannot run: %s" % (tool, error.strerror or error)
    if run.returncode != 0:
        text = (run.stderr.strip() or run.stdout.strip()).splitlines()
        return " ".join(line.strip() for line in text) or "%s exit status %d" % (tool, run.returncode)
    return None


def _new_file_mode():
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def replace_read_back(target, text, tool):
    """Replaces `target` by `text` once `tool` (cdpr_kinematics) has read it: NotReadBack
    (target untouched, no temporary file left) when there is no tool or it refuses."""
    if tool is None:
        raise NotReadBack("no cdpr_kinematics found to read the result back (build the package:"
                          " scripts/build.sh, or set CDPR_BUILD_DIR to a build)")
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        mode = _new_file_mode()
    try:
        handle, temporary = tempfile.mkstemp(prefix=".calibrate-", suffix=".yaml",
                                             dir=os.path.dirname(target))
    except OSError as error:
        raise CalibrationError("%s: cannot write: %s" % (target, error.strerror))
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            stream.write(text)
        refused = core_refusal(tool, temporary)
        if refused is not None:
            raise NotReadBack("the core refuses the result: %s" % refused)
        os.chmod(temporary, mode)
        os.replace(temporary, target)
    except OSError as error:
        raise CalibrationError("%s: cannot write: %s" % (target, error.strerror or error))
    finally:
        if os.path.lexists(temporary):
            os.unlink(temporary)
