"""Writing outputs so that they are never lost, replaced by accident or half-written.

* :func:`atomic_write` writes one file through a uniquely named temporary file in the same
  directory, renamed over the target when complete; the file gets the mode an ordinary new
  file gets under the user's umask (or keeps the mode of the file it replaces). A target
  that is not a regular file (a device such as /dev/null, a FIFO) is written through, never
  replaced; a symbolic link is followed (the file it points to is replaced, the link stays).
* :func:`write_json` and :func:`write_csv` write records (lists of dicts) through it, every
  value made JSON-safe by :func:`json_safe` (non-finite floats become null, numpy scalars plain
  numbers); :func:`print_text` writes text to standard output or error, naming the stream when
  the write fails.
* :class:`OutputSet` writes a whole output directory: every file goes into a private staging
  directory beside it, and :meth:`OutputSet.publish` swaps the staging directory with the
  output directory in one atomic ``renameat2(RENAME_EXCHANGE)`` (files of the old directory
  that no earlier set wrote, i.e. the user's own, are carried over as hard links first; a hidden
  manifest ``.linmotor-set`` lists each set's files). The directory
  therefore holds the complete previous set or the complete new set, whatever happens;
  publishers of the same directory take turns (an ``flock`` on its parent). An interrupted
  writer removes its staging directory; one killed outright leaves it behind, and the next
  writer of the same directory removes it (its name carries the dead writer's pid).
"""

from __future__ import annotations

import errno
import fcntl
import json
import math
import os
import shutil
import stat
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

__all__ = ["OutputSet", "atomic_write", "check_apart", "check_input_file", "csv_duplicate", "csv_error", "check_writable_dir", "check_writable_file", "file_stem",
           "json_safe", "print_text", "read_text", "stdout_closed", "write_csv", "write_json"]

#: the largest input file read: scenario and sweep files are kilobytes, logs and maps megabytes
MAX_INPUT_BYTES = 2 * 1024**3

_STAGE = ".linmotor-staging-"


def file_stem(*parts: str) -> str:
    """The one style of every output file name: the parts in lower case, joined by ``_``, every
    character but letters, digits and ``.`` made ``_`` (``("dcarc-case1-set1", "PID")`` ->
    ``dcarc_case1_set1_pid``)."""
    return "_".join("".join(ch if ch.isalnum() or ch == "." else "_" for ch in str(p)).lower() for p in parts)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _target(path: Path) -> Path:
    """The path a write lands on: a symbolic link's target (followed), else the path."""
    return Path(os.path.realpath(path)) if path.is_symlink() else path


@contextmanager
def _write_through(path: Path, mode: str):
    flags = os.O_WRONLY
    if stat.S_ISFIFO(path.stat().st_mode):
        flags |= os.O_NONBLOCK  # fails at once (ENXIO) when no process reads the FIFO
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        if exc.errno == errno.ENXIO:
            raise OSError(exc.errno, "it is a FIFO that no process reads", str(path)) from None
        raise
    if flags & os.O_NONBLOCK:
        os.set_blocking(fd, True)
    with os.fdopen(fd, mode, encoding=None if "b" in mode else "utf-8") as f:
        yield f


@contextmanager
def atomic_write(path, mode: str = "w"):
    """Write ``path`` completely or not at all (see the module doc); yields a file object."""
    path = _target(Path(path))
    if path.exists() and not path.is_file() and not path.is_dir():
        try:
            with _write_through(path, mode) as f:  # /dev/null, a FIFO, a terminal: never replaced
                yield f
        except OSError as exc:
            if exc.filename is None:
                exc.filename = str(path)
            raise
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        perm = stat.S_IMODE(path.stat().st_mode)
    except FileNotFoundError:
        perm = 0o666 & ~_umask()
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        os.fchmod(fd, perm)
        with os.fdopen(fd, mode, encoding=None if "b" in mode else "utf-8") as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise



# ---- records as JSON and CSV ------------------------------------------------------------------

def json_safe(v):
    """JSON-safe values: non-finite floats become null, numpy scalars plain numbers (in dicts,
    lists and tuples too)."""
    if isinstance(v, dict):
        return {k: json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_safe(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        try:
            v = v.item()
        except (TypeError, ValueError):
            pass
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def stdout_closed() -> bool:
    """Whether standard output was closed when the command started (``>&-``): the command line
    then puts /dev/null in its place, marked ``linmotor_closed``, so that stray prints cannot fail,
    but an output asked of standard output would be lost."""
    return sys.stdout is None or bool(getattr(sys.stdout, "linmotor_closed", False))


def print_text(text: str, stream) -> None:
    """``text`` and a newline on ``stream``, flushed; an OSError other than a broken pipe names
    the stream (standard output or standard error) as its file."""
    try:
        stream.write(text + "\n")
        stream.flush()
    except OSError as exc:
        if exc.filename is None and not isinstance(exc, BrokenPipeError):
            exc.filename = "standard output" if stream is sys.stdout else "standard error"
        raise


def write_json(records, dest) -> None:
    """Records (or any JSON-safe value) as indented JSON into ``dest`` (``-``: standard output),
    written atomically; an OSError names ``dest``."""
    text = json.dumps(json_safe(records), indent=2)
    if str(dest) == "-":
        print_text(text, sys.stdout)
        return
    try:
        with atomic_write(Path(dest)) as f:
            f.write(text + "\n")
    except OSError as exc:
        if exc.filename is None:
            exc.filename = str(dest)
        raise


def write_csv(records: list, dest) -> None:
    """Records as CSV, one column per key in order of appearance (lists and dicts as JSON text),
    written atomically."""
    import csv

    cols: list = []
    for r in records:
        cols += [k for k in r if k not in cols]
    with atomic_write(dest) as f:
        w = csv.DictWriter(f, fieldnames=cols, lineterminator="\n")
        w.writeheader()
        for r in records:
            w.writerow({k: json.dumps(json_safe(v)) if isinstance(v, (list, tuple, dict)) else json_safe(v)
                        for k, v in r.items()})

# ---- inputs -------------------------------------------------------------------------------------

def check_input_file(path, what: str, max_bytes: int = MAX_INPUT_BYTES) -> Path:
    """The path of a regular, readable file of at most ``max_bytes``; ValueError (path, reason) else.

    A device (/dev/zero), a FIFO or a directory is refused before any byte is read: reading
    one could block or never end."""
    if str(path) == "":
        raise ValueError(f"{what} '': is an empty path; accepted is a file path")
    p = Path(path)
    try:
        st = p.stat()
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ValueError(f"{path}: cannot be read: a symbolic link loop") from None
        if p.is_symlink():
            raise ValueError(f"{path}: cannot be read: a symbolic link to nothing") from None
        raise ValueError(f"{path}: no such file" if exc.errno == errno.ENOENT
                         else f"{path}: cannot be read: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise ValueError(f"{path}: is a directory, accepted is {what}")
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{path}: is not a regular file (a device, FIFO or socket), accepted is {what}")
    if st.st_size > max_bytes:
        raise ValueError(f"{path}: is {st.st_size / 1e6:.0f} MB, accepted is {what} of at most "
                         f"{max_bytes / 1e6:.0f} MB")
    return p


def read_text(path, what: str, max_bytes: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text of a file checked by :func:`check_input_file` (a BOM is dropped); ValueError
    naming the byte that is not UTF-8."""
    p = check_input_file(path, what, max_bytes)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ValueError(f"{path}: cannot be read: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
                         f"accepted is {what} in UTF-8") from None


def is_number(text: str) -> bool:
    """Whether ``text`` reads as a float (a CSV cell that is a number, not a column name)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def csv_duplicate(path) -> str | None:
    """The first column name that the header row of the CSV file ``path`` repeats (its first line that
    is neither empty nor a ``#`` comment), or None. A reader such as pandas renames the second
    ``x`` to ``x.1``, so the repeat has to be found in the file itself."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.strip() and not line.lstrip().startswith("#"):
                fields = [c.strip() for c in line.split(",")]
                seen = set()
                for c in fields:
                    if c and c in seen and not is_number(c):  # a first row of numbers is no header
                        return c
                    seen.add(c)
                return None
    return None


def csv_error(path, exc: BaseException, what: str) -> str:
    """The one-line message for a CSV file ``path`` that a reader (pandas) could not read: what is
    wrong with the file in its own terms (empty, a row with more fields than the header, not UTF-8)
    and ``what`` is accepted, never the library's own wording."""
    import re

    if isinstance(exc, UnicodeDecodeError):
        bad = exc.object[exc.start:exc.start + 1]
        byte = f"byte 0x{bad[0]:02x} " if bad else ""
        return f"{path}: is not UTF-8 text ({byte}at offset {exc.start}); accepted is {what} in UTF-8"
    if isinstance(exc, OSError):
        return f"{path}: cannot be read: {exc.strerror or exc}"
    text = " ".join(str(exc).split())
    m = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", text)
    if m:
        return (f"{path}: line {m.group(2)} has {m.group(3)} fields where the header row has {m.group(1)}; "
                f"accepted is {what} whose rows have as many comma-separated fields as the header")
    if "No columns to parse" in text or type(exc).__name__ == "EmptyDataError":
        return f"{path}: is empty (no header row); accepted is {what} whose first row names the columns"
    if "EOF inside string" in text or "quote" in text.lower():
        return f"{path}: a quoted field is not closed; accepted is {what} of comma-separated numbers"
    return f"{path}: is not comma-separated rows under a header row; accepted is {what}"


# ---- checks made before anything runs --------------------------------------------------------

def _name_max(directory: Path) -> int:
    try:
        return int(os.pathconf(directory, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def _existing_ancestor(p: Path) -> Path:
    p = p.absolute()
    while not p.exists():
        if p.is_symlink():  # a dangling link
            raise OSError(errno.ENOENT, "a symbolic link points to nothing", str(p))
        p = p.parent
    return p


def _check_components(p: Path, what: str) -> None:
    for part in p.absolute().parts:
        if len(os.fsencode(part)) > 255:
            raise ValueError(f"{what} {p}: the name {part[:20]}... is too long for the file system "
                             f"({len(os.fsencode(part))} bytes, accepted is at most 255)")
    anc = _existing_ancestor(p)
    if not anc.is_dir():
        raise ValueError(f"{what} {p}: {anc} is not a directory, so nothing can be created below it")
    _probe(anc, what, p)


def _probe(directory: Path, what: str, p: Path) -> None:
    """Create and remove a file in ``directory``: the one check that holds for root and read-only mounts."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".linmotor-probe-", dir=directory)
    except OSError as exc:
        raise ValueError(f"{what} {p}: {directory} is not writable ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(tmp)


def check_writable_dir(p: Path, what: str = "--out") -> None:
    """ValueError (with the path and the reason) unless ``p`` can be made an output directory.

    Accepted: a new directory, an empty one, or an earlier output directory of linmotor (it holds
    the manifest or a metrics.json). Refused: the current directory or one that contains it (the
    set is published by swapping the directory: a shell sitting in it would be left in the old
    one), and a directory of other files (linmotor would not replace a directory it did not write).
    """
    if str(p) == "":
        raise ValueError(f"{what} '': is an empty path; accepted is a directory path")
    try:
        real = Path(os.path.realpath(p, strict=False))
        here = Path.cwd().resolve()
        if real == here or real in here.parents:
            raise ValueError(f"{what} {p}: is the current directory or contains it; accepted is a directory "
                             "below it (e.g. results/)")
        if p.is_symlink() and not p.exists():
            try:
                os.path.realpath(p, strict=True)
            except OSError as exc:
                raise ValueError(f"{what} {p}: is a symbolic link {'loop' if exc.errno == errno.ELOOP else 'to nothing'}"
                                 "; accepted is a directory path") from None
        if p.exists() and not p.is_dir():
            raise ValueError(f"{what} {p}: exists and is not a directory; accepted is a directory path")
        if p.is_dir() and not (p / MANIFEST).is_file() and not (p / "metrics.json").is_file() \
                and any(not c.name.startswith(".") for c in p.iterdir()):
            raise ValueError(f"{what} {p}: holds files that linmotor did not write; accepted is a new or empty "
                             "directory, or an earlier output directory of linmotor")
        _check_components(p if p.exists() else p.parent, what)
        if p.exists():
            _probe(p.absolute().parent, what, p)  # the new set is staged beside the directory
        elif len(os.fsencode(p.name)) + len(_STAGE) + 16 > _name_max(_existing_ancestor(p.parent)):
            raise ValueError(f"{what} {p}: the name is too long for the file system")
    except OSError as exc:
        raise ValueError(f"{what} {p}: {exc.strerror or exc}") from None


def check_writable_file(p: Path, what: str = "--json") -> None:
    """ValueError (with the path and the reason) unless ``p`` can be written as a file."""
    if str(p) == "":
        raise ValueError(f"{what} '': is an empty path; accepted is a file path or - (standard output)")
    try:
        if p.is_symlink():
            try:
                os.path.realpath(p, strict=True)
            except OSError as exc:
                if exc.errno == errno.ELOOP:
                    raise ValueError(f"{what} {p}: is a symbolic link loop; accepted is a file path") from None
        t = _target(p)
        if t.is_dir():
            raise ValueError(f"{what} {p}: is a directory; accepted is a file path or - (standard output)")
        if t.exists() and not t.is_file():
            if not os.access(t, os.W_OK):
                raise ValueError(f"{what} {p}: is not writable (permission denied)")
            return  # a device or FIFO: written through, nothing is created beside it
        if len(os.fsencode(t.name)) + 16 > _name_max(_existing_ancestor(t.parent)):
            raise ValueError(f"{what} {p}: the name is too long for the file system "
                             f"({len(os.fsencode(t.name))} bytes)")
        _check_components(t.parent, what)
    except OSError as exc:
        raise ValueError(f"{what} {p}: {exc.strerror or exc}") from None


def _identity(path) -> tuple | None:
    """What a path names, after symbolic links: an existing regular file by its inode (a hard
    link is the same file), a path to be created by its resolved path; None for what is written
    through and never replaced (standard output ``-``, a device, a FIFO)."""
    if str(path) == "-":
        return None
    try:
        st = os.stat(path)
    except OSError:
        return ("path", os.path.realpath(path))
    if not stat.S_ISREG(st.st_mode):
        return None
    return ("file", st.st_dev, st.st_ino)


def check_apart(outputs, inputs=()) -> None:
    """ValueError unless each output (``(option, path)`` pairs; None paths are skipped) is a file of
    its own: not an input of the command (``(what, path)`` pairs: the scenario, a log, a store it
    reads) and not another output, after symbolic and hard links. Standard output and devices
    are written through and may be shared."""
    seen = []
    for what, path in inputs:
        if path is not None:
            ident = _identity(path)
            if ident is not None:
                seen.append((ident, f"the {what} {path}, an input of the command"))
    for opt, path in outputs:
        if path is None:
            continue
        ident = _identity(path)
        if ident is None:
            continue
        for other, label in seen:
            if other == ident:
                raise ValueError(f"{opt} {path}: is the same file as {label}; accepted is an output file that "
                                 "is neither an input nor another output of the command")
        seen.append((ident, f"{opt} {path}, another output of the command"))


# ---- a whole output directory ----------------------------------------------------------------

_libc = None


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    global _libc
    import ctypes

    try:
        if _libc is None:
            _libc = ctypes.CDLL(None, use_errno=True)
        fn = _libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    r = fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    if r == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


MANIFEST = ".linmotor-set"


def _manifest(d: Path) -> set:
    try:
        return set((d / MANIFEST).read_text(encoding="utf-8").splitlines())
    except (OSError, UnicodeDecodeError):
        return set()


def _write_manifest(d: Path) -> None:
    names = sorted(str(p.relative_to(d)) for p in d.rglob("*") if p.is_file() and p.name != MANIFEST)
    with atomic_write(d / MANIFEST) as f:
        f.write("\n".join(names) + "\n")


def _carry_over(old: Path, new: Path) -> None:
    """Carry into ``new`` everything of ``old`` that ``new`` does not have and that no earlier set
    wrote (the manifest lists those): the user's own files, hidden ones included, as hard links
    (the same inode: mode, owner and times unchanged; copied with them where a link cannot be
    made), symbolic links as links, and the user's directories, empty ones too, with their mode,
    owner and times. Outputs of an earlier set that the new set does not repeat are not carried,
    nor directories that held only those. Anything that cannot be carried (an unreadable
    directory) is an OSError: the publication stops and the old directory stays as it is."""
    earlier = _manifest(old)
    ours = {str(p) for e in earlier for p in Path(e).parents}  # directories an earlier set wrote into
    user_dirs = []

    def fail(exc):
        raise OSError(exc.errno, f"cannot carry over what linmotor did not write ({exc.strerror})",
                      exc.filename)

    for root, dirs, files in os.walk(old, onerror=fail):
        rel = Path(root).relative_to(old)
        keep = []
        for d in dirs:
            if rel == Path(".") and d.startswith(_STAGE):
                continue
            if (Path(root) / d).is_symlink():
                files.append(d)  # a link to a directory is carried as the link
                continue
            keep.append(d)
            if str(rel / d) not in ours:
                user_dirs.append(rel / d)
        dirs[:] = keep
        for f in files:
            if (rel == Path(".") and f == MANIFEST) or str(rel / f) in earlier:
                continue
            src, dst = Path(root) / f, new / rel / f
            if dst.exists() or dst.is_symlink():
                continue
            dst.parent.mkdir(parents=True, exist_ok=True)
            try:
                os.link(src, dst, follow_symlinks=False)
            except OSError:
                shutil.copy2(src, dst, follow_symlinks=False)
                _chown_like(src, dst)
    for rel in user_dirs:
        (new / rel).mkdir(parents=True, exist_ok=True)
    for rel in sorted(user_dirs, key=lambda r: len(r.parts), reverse=True):  # the deepest first
        if (new / rel).is_dir() and not (new / rel).is_symlink():
            st = os.stat(old / rel, follow_symlinks=False)
            os.chmod(new / rel, stat.S_IMODE(st.st_mode))
            _chown_like(old / rel, new / rel)
            os.utime(new / rel, ns=(st.st_atime_ns, st.st_mtime_ns))


def _chown_like(src: Path, dst: Path) -> None:
    st = os.stat(src, follow_symlinks=False)
    try:
        os.chown(dst, st.st_uid, st.st_gid, follow_symlinks=False)
    except OSError:  # not permitted for an ordinary user: the owner stays the writer
        pass


class OutputSet:
    """An output directory written as one set (see the module doc).

    Use as a context manager: ``with OutputSet(dir) as out: ... out.path / "x.json" ...;
    out.publish()``. Leaving the block without :meth:`publish` (an error, Ctrl-C, SIGTERM)
    removes the staging directory and leaves ``dir`` as it was.
    """

    def __init__(self, directory):
        self.target = Path(directory)
        self.path: Path | None = None

    def __enter__(self) -> "OutputSet":
        t = self.target.absolute()
        t.parent.mkdir(parents=True, exist_ok=True)
        self._clean_stale(t)
        try:
            with _signals_held():  # a signal between the directory's creation and its record here would leak it
                self.path = Path(tempfile.mkdtemp(prefix=f"{_STAGE}{t.name}.{os.getpid()}.", dir=t.parent))
            os.chmod(self.path, 0o777 & ~_umask())
        except BaseException:  # __exit__ runs only once __enter__ has returned
            self.__exit__()
            raise
        return self

    @staticmethod
    def _clean_stale(t: Path) -> None:
        prefix = f"{_STAGE}{t.name}."
        for p in t.parent.glob(f"{prefix}*"):
            try:
                pid = int(p.name[len(prefix):].split(".")[0])
            except ValueError:
                continue
            if not _pid_alive(pid):
                shutil.rmtree(p, ignore_errors=True)

    def publish(self) -> Path:
        """Make the staged set the content of the directory, atomically."""
        t = self.target.absolute()
        fd = os.open(t.parent, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)  # one publisher of this parent at a time
            _write_manifest(self.path)
            if t.exists() or t.is_symlink():
                if not t.is_dir():
                    raise OSError(errno.ENOTDIR, "exists and is not a directory", str(t))
                real = Path(os.path.realpath(t))
                _carry_over(real, self.path)
                os.chmod(self.path, stat.S_IMODE(real.stat().st_mode))
                _chown_like(real, self.path)
                if not _exchange(self.path, real):  # pragma: no cover - non-Linux
                    old = real.with_name(real.name + f".{os.getpid()}.old")
                    os.rename(real, old)
                    os.rename(self.path, real)
                    self.path = old
                shutil.rmtree(self.path, ignore_errors=True)
            else:
                os.rename(self.path, t)
            self.path = None
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
        return self.target

    def __exit__(self, *exc) -> None:
        if self.path is not None:
            with _signals_held():  # a second signal does not stop the removal half-way
                shutil.rmtree(self.path, ignore_errors=True)
                self.path = None


@contextmanager
def _signals_held():
    """Ctrl-C, SIGTERM and SIGHUP held back (delivered, and their handlers run, at the end)."""
    import signal

    held = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    except (AttributeError, OSError, ValueError):  # pragma: no cover - a platform without it
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
