"""Writing output so that a reader never sees half of it: each file is written to a
temporary name in its directory and renamed over the target when complete, and a run's
folder is staged beside the output folder and takes its place when complete."""

import json
import os
import shutil
import tempfile
from contextlib import contextmanager


@contextmanager
def atomic_open(path, mode="w", newline=""):
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=directory)
    umask = os.umask(0)  # mkstemp makes 0600; give the file the mode a plain open() would
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        with os.fdopen(fd, mode, newline=newline) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json(path, obj):
    with atomic_open(path, newline=None) as f:
        json.dump(obj, f, indent=2, sort_keys=False)
        f.write("\n")


# --- output folders ---------------------------------------------------------------------
#
# A run is written into a staging folder beside its output folder; when complete it takes
# the output folder's place in one rename (an exchange where the kernel has one), so the
# folder is always the previous run or the new one, never a mix. A run killed before that
# leaves only its staging folder, ``.NAME.usrt-*``, beside the output folder.

# what usrt-run may leave in an output folder: a folder holding anything else is not one
OUTPUT_NAMES = ("solution.csv", "setpoints.csv", "summary.json", "can_log.csv", "can_log.partial.csv", "plant.csv",
                "trajectory.csv", "moment.csv",
                "tail.xml")
OUTPUT_SUFFIXES = (".png", ".gif")


def _is_output_file(name):
    # (a hidden .tmp: what atomic_open leaves when the process is killed mid-file)
    return name in OUTPUT_NAMES or name.endswith(OUTPUT_SUFFIXES) or (name.startswith(".") and name.endswith(".tmp"))


def check_output_folder(path, option="--out"):
    """Refuse, before anything is computed or written, a folder usrt-run could not make
    its output folder: a file (or under one), one that cannot be written, the current
    folder, or a folder holding files usrt-run did not write.

    :raises InputError: naming the folder and why."""
    from usrt.errors import InputError

    path = os.path.realpath(path)  # a link to a folder: the folder is replaced, the link kept
    where = f"{option} {path}"
    if os.path.exists(path) and not os.path.isdir(path):
        raise InputError(f"{where}: is a file, not a folder")
    cwd = os.getcwd()
    if cwd == path or cwd.startswith(path.rstrip(os.sep) + os.sep):
        raise InputError(f"{where}: is (or holds) the current folder, which a run cannot replace; name a folder "
                         f"below it")
    if os.path.isdir(path):
        try:
            foreign = sorted(n for n in os.listdir(path) if not _is_output_file(n))
        except OSError as e:
            raise InputError(f"{where}: cannot be read ({e.strerror})") from None
        if not foreign and os.listdir(path) and not os.path.isfile(os.path.join(path, "summary.json")):
            foreign = ["(no summary.json)"]
        if foreign:
            raise InputError(f"{where}: holds {foreign[0]!r}: not a usrt-run output folder, and a run replaces its "
                             f"output folder whole; name a new or empty folder")
    # the nearest folder that exists must take a new folder
    probe = os.path.dirname(path)
    while not os.path.isdir(probe):
        if os.path.exists(probe):
            raise InputError(f"{where}: {probe} is a file, not a folder")
        probe = os.path.dirname(probe)
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".usrt-probe-", dir=probe))
    except OSError as e:
        raise InputError(f"{where}: cannot write in {probe} ({e.strerror})") from None


def _exchange(a, b):
    """Swap two paths in one step (Linux renameat2 RENAME_EXCHANGE); False where the
    kernel or the file system cannot."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    return renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


@contextmanager
def staged_folder(path):
    """Yield a new, empty staging folder beside ``path``; when the block ends normally the
    staging folder becomes ``path`` (a previous folder there is removed), on an exception
    it is removed and ``path`` is untouched.

    :raises InputError: (before yielding) as :func:`check_output_folder`."""
    from usrt.errors import InputError

    check_output_folder(path)
    path = os.path.realpath(path)
    parent = os.path.dirname(path)
    try:
        os.makedirs(parent, exist_ok=True)
        stage = tempfile.mkdtemp(prefix=f".{os.path.basename(path)}.usrt-", dir=parent)
    except OSError as e:
        raise InputError(f"--out {path}: cannot write in {parent} ({e.strerror})") from None
    umask = os.umask(0)  # mkdtemp makes 0700; give the folder the mode a plain mkdir would
    os.umask(umask)
    os.chmod(stage, 0o777 & ~umask)
    try:
        yield stage
        if not os.path.isdir(path):
            os.rename(stage, path)
        elif _exchange(stage, path):
            shutil.rmtree(stage)  # now the previous run
        else:
            old = tempfile.mkdtemp(prefix=f".{os.path.basename(path)}.usrt-old-", dir=parent)
            os.rename(path, os.path.join(old, "run"))
            os.rename(stage, path)
            shutil.rmtree(old)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
