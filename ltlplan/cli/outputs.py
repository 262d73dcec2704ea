"""Every file a command writes, declared up front, checked before any heavy work, written all or none.

This module is the only place in the command line that writes a file. A command declares each output of
its run (:meth:`Outputs.add`, :meth:`Outputs.add_prefix` for a group such as ``--prism PREFIX``,
:meth:`Outputs.add_directory` for ``demo --out``) and its input files (:meth:`Outputs.add_input`), then
calls :meth:`Outputs.prepare` before it loads or computes anything large, and loads its scenario inside
:meth:`Outputs.reading`, which adds every file the loading opens (a map's image, its masks) to the
inputs. The rules ([spec §10]):

* an output that is an input of the run (the same file, by device and inode, so also through a symbolic
  or hard link), or that two options name, is refused;
* an existing output that is not a regular file (a device such as ``/dev/null``, a FIFO, a socket, a
  directory) is refused, never replaced; a symbolic link is written through to its target, and a dangling
  one is refused;
* an output whose file or directory cannot be written is refused: :meth:`prepare` asks ``os.access`` and
  then creates the output's temporary file in the target's own directory, which is the test that also
  holds for root and for read-only or special file systems (``/proc``), where ``os.access`` can say yes;
* ``-`` is standard output, for the options that allow it (``--json``); the run's summary then moves to
  standard error, and the document is written in chunks (:func:`write_stdout`) so that a reader leaving
  part way (``| head -c 10``) ends the run with status 141 whatever the size.

Why the outputs appear together or not at all: each output is written completely into its temporary file,
which lies in the target's own directory, so that the final ``os.replace`` is an atomic rename on one file
system. :meth:`commit` renames only after every output of the run has been written; before that, any
failure or interrupt leaves the targets as they were, and :meth:`discard` (also run on leaving the
``with`` block without a commit) removes the temporary files and any directory this run created.
Between the first and the last rename an interrupt is ignored (the run is complete by then, and renames
take microseconds), and each target is checked once more just before the renames, so a device node that
appeared meanwhile is not replaced. What remains possible is only a race with another process that
changes the directory during those microseconds. New files get the usual permissions, ``0o666 & ~umask``.
The module is a little over 500 lines because every write of the command line, with its checks, is here.
"""

from __future__ import annotations

import contextlib
import contextvars
import io
import json
import os
import signal
import stat
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

from ltlplan.errors import InputError

STDOUT = "-"
TMP_SUFFIX = ".ltlplan-tmp"


# Files opened while an Outputs.reading() block runs in this context (see Outputs.reading).
_READING: contextvars.ContextVar[list[str] | None] = contextvars.ContextVar("ltlplan_reading", default=None)
_HOOKED = False


def _audit(event: str, args: tuple) -> None:
    if event == "open":
        record = _READING.get()
        if record is not None and isinstance(args[0], (str, bytes, os.PathLike)):
            record.append(os.fsdecode(args[0]))


class OutputError(InputError):
    """An output path refused, or an output that could not be written; ``source`` is the option."""


@dataclass(eq=False)
class Target:
    """One declared output: the option that names it, the path as given, and where it will land.

    ``path`` is the resolved destination (symbolic links followed) once :meth:`Outputs.prepare` ran; it
    stays None for standard output. ``tmp`` is the staging file in the destination's directory.
    """

    option: str
    given: str
    stdout: bool = False
    suffixes: tuple[str, ...] = ()
    path: Path | None = None
    tmp: Path | None = None
    inode: tuple[int, int] | None = None
    staged: bool = False
    document: dict[str, Any] | None = field(default=None, repr=False)
    text: str | None = field(default=None, repr=False)

    def refuse(self, message: str) -> OutputError:
        return OutputError(message, source=self.option)


_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISSOCK, "a socket"))


def _kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# The signals that stop a run: Ctrl-C (SIGINT) and a polite kill (SIGTERM, what ``kill``, systemd and job
# schedulers send), handled alike so that neither leaves a file behind ([spec §10]).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def stop_signals_handled_by(handler: Callable[[int, Any], None]) -> Iterator[None]:
    """Run the block with ``handler`` for SIGINT and SIGTERM, then restore the previous handlers.

    Only the main thread may set signal handlers; elsewhere the block runs with the handlers it has. The
    command line's interrupt policies (ignored, recorded, held) are all this one mechanism.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.signal(signum, handler) for signum in STOP_SIGNALS}
    try:
        yield
    finally:
        for signum, before in previous.items():
            signal.signal(signum, before)


def _interrupts_ignored() -> contextlib.AbstractContextManager[None]:
    """Ignore SIGINT and SIGTERM while the block runs (main thread only): the run is already complete."""
    return stop_signals_handled_by(lambda signum, frame: None)


class Outputs:
    """The outputs of one run: declare, :meth:`prepare`, stage (``write_*``), then :meth:`commit`.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with Outputs() as out:
    ...     a = out.add("--json", str(d / "a.json"))
    ...     b = out.add("--smv", str(d / "a.json"))
    ...     out.prepare()
    Traceback (most recent call last):
    ...
    ltlplan.cli.outputs.OutputError: --smv: '.../a.json' is also the output of --json ('.../a.json');
    name each output once
    >>> with Outputs() as out:
    ...     a = out.add("--json", str(d / "a.json"))
    ...     out.prepare()
    ...     out.write_json(a, {"found": True})
    ...     out.commit()
    >>> sorted(p.name for p in d.iterdir()), (d / "a.json").read_text()
    (['a.json'], '{\\n "found": true\\n}\\n')
    """

    def __init__(self) -> None:
        self._targets: list[Target] = []
        self._directories: list[tuple[str, str]] = []
        self._inputs: list[tuple[str, str]] = []
        self._created_dirs: list[Path] = []
        self._prepared = False
        self._committed = False

    # -- declaring ---------------------------------------------------------------------------------

    def add(self, option: str, path: str | None, *, suffixes: Sequence[str] = (),
            stdout: bool = False) -> Target | None:
        """Declare the output of ``option`` at ``path`` (None: the option was not given).

        ``suffixes`` restricts the file name's ending (``.png``, ``.pdf``, ``.svg`` for figures);
        ``stdout`` lets ``-`` mean standard output.
        """
        if path is None:
            return None
        target = Target(option, os.fspath(path), stdout=stdout and path == STDOUT,
                        suffixes=tuple(s.lower() for s in suffixes))
        self._targets.append(target)
        return target

    def add_prefix(self, option: str, prefix: str | None,
                   extensions: Sequence[str]) -> dict[str, Target] | None:
        """Declare the files ``prefix.ext`` for each extension (``--prism PREFIX``: tra, lab, sta)."""
        if prefix is None:
            return None
        if prefix == STDOUT:
            raise OutputError(f"takes a file name prefix; '-' (standard output) cannot hold "
                              f"{len(extensions)} files", source=option)
        if prefix == "" or prefix.endswith((os.sep, "/")) or os.path.basename(prefix) in (".", ".."):
            raise OutputError(f"takes a file name prefix such as out/model, got {prefix!r}", source=option)
        return {ext: self._new(option, f"{prefix}.{ext}") for ext in extensions}

    def _new(self, option: str, given: str) -> Target:
        target = Target(option, given)
        self._targets.append(target)
        return target

    def add_directory(self, option: str, directory: str, names: Sequence[str]) -> dict[str, Target]:
        """Declare the files ``names`` inside ``directory``, which :meth:`prepare` creates if missing."""
        if directory == STDOUT:
            raise OutputError("takes a directory; '-' (standard output) cannot hold files", source=option)
        if directory == "":
            raise OutputError("an empty directory name (write . for the current directory)", source=option)
        self._directories.append((option, os.fspath(directory)))
        return {name: self._new(option, os.path.join(directory, name)) for name in names}

    def add_input(self, path: str | os.PathLike, what: str = "an input") -> None:
        """Record an input file of the run; an output that is the same file is refused."""
        self._inputs.append((os.fspath(path), what))
        if self._prepared:
            self._check_inputs()

    @contextmanager
    def reading(self, what: str = "read by this run") -> Iterator[None]:
        """Record every file opened inside the block as an input of the run, then check the outputs.

        A scenario on an occupancy-grid map reads more files than the one named on the command line (the
        map's YAML, its image, the masks, [spec §8]); the loader need not list them, because Python's
        audit hook sees each ``open`` ([PEP 578]), in this context only. The hook is installed once per
        process and does nothing outside these blocks.
        """
        global _HOOKED
        if not _HOOKED:
            sys.addaudithook(_audit)
            _HOOKED = True
        record: list[str] = []
        token = _READING.set(record)
        try:
            yield
        finally:
            _READING.reset(token)
        for path in dict.fromkeys(record):
            if os.path.isfile(path):
                self._inputs.append((path, what))
        if self._prepared:
            self._check_inputs()

    @property
    def committed(self) -> bool:
        """Whether :meth:`commit` has renamed every output into place (the run's files are complete)."""
        return self._committed

    @property
    def claims_stdout(self) -> bool:
        """Whether some output is standard output (then nothing else may print there)."""
        return any(t.stdout for t in self._targets)

    # -- checking ----------------------------------------------------------------------------------

    def prepare(self) -> None:
        """Check every declared output and create its temporary file; raise OutputError on the first bad one.

        Cheap: call it before loading or computing anything large.
        """
        for option, directory in self._directories:
            self._make_directory(option, directory)
        seen: dict[object, Target] = {}
        for target in self._targets:
            self._resolve(target)
            if target.stdout:
                key: object = STDOUT
            else:
                key = target.path
            for k in (key, target.inode):
                if k is None:
                    continue
                if k in seen:
                    other = seen[k]
                    raise target.refuse(f"{target.given!r} is also the output of {other.option} "
                                        f"({other.given!r}); name each output once")
                seen[k] = target
        self._check_inputs()
        mode = 0o666 & ~_umask()
        for target in self._targets:
            if target.stdout:
                continue
            assert target.path is not None
            # The temporary file is the real writability test, and where the output is staged.
            try:
                fd, tmp = tempfile.mkstemp(dir=target.path.parent, prefix=f".{target.path.name[:100]}.",
                                           suffix=TMP_SUFFIX)
            except OSError as exc:
                raise target.refuse(f"cannot write {target.given!r}: cannot create a file in "
                                    f"{str(target.path.parent)!r} ({exc.strerror})") from None
            target.tmp = Path(tmp)
            try:
                os.fchmod(fd, mode)  # mkstemp creates 0600; outputs get the usual permissions
            finally:
                os.close(fd)
        self._prepared = True

    def _make_directory(self, option: str, directory: str) -> None:
        path = Path(directory)
        if path.is_symlink() and not path.exists():
            raise OutputError(f"{directory!r} is a symbolic link to {os.readlink(path)!r}, which does not "
                              "exist", source=option)
        if path.exists():
            if not path.is_dir():
                raise OutputError(f"{directory!r} exists and is not a directory", source=option)
            return
        missing = []
        probe = Path(os.path.abspath(path))
        while not probe.exists():
            if probe.is_symlink():
                raise OutputError(f"{str(probe)!r} is a dangling symbolic link", source=option)
            missing.append(probe)
            probe = probe.parent
        if not probe.is_dir():
            raise OutputError(f"cannot create directory {directory!r}: {str(probe)!r} is not a directory",
                              source=option)
        for level in reversed(missing):
            try:
                level.mkdir()
            except OSError as exc:
                raise OutputError(f"cannot create directory {directory!r} ({exc.strerror})",
                                  source=option) from None
            self._created_dirs.append(level)

    def _resolve(self, target: Target) -> None:
        given = target.given
        if target.stdout:
            return
        if given == "":
            raise target.refuse("an empty file name")
        if given == STDOUT:
            raise target.refuse("'-' (standard output) is accepted only by --json; "
                                "write ./- for a file named -")
        if given.endswith(os.sep) or given.endswith("/."):
            raise target.refuse(f"{given!r} names a directory, not a file")
        if target.suffixes and Path(given).suffix.lower() not in target.suffixes:
            raise target.refuse(f"{given!r} must end in {' or '.join(target.suffixes)}")
        path = Path(given)
        if path.is_symlink():
            try:
                final = Path(os.path.realpath(path, strict=True))
            except OSError:
                raise target.refuse(f"{given!r} is a symbolic link to {os.readlink(path)!r}, which does not "
                                    "exist (or loops)") from None
        else:
            final = Path(os.path.realpath(path))
        try:
            st: os.stat_result | None = os.stat(final)
        except FileNotFoundError:
            st = None
        except OSError as exc:
            raise target.refuse(f"cannot use {given!r} ({exc.strerror})") from None
        if st is not None:
            if not stat.S_ISREG(st.st_mode):
                raise target.refuse(f"{given!r} exists and is {_kind(st.st_mode)}; ltlplan replaces only "
                                    "regular files")
            if not os.access(final, os.W_OK):
                raise target.refuse(f"{given!r} is not writable")
            target.inode = (st.st_dev, st.st_ino)
        parent = final.parent
        if not parent.is_dir():
            shown = os.path.dirname(given) or "."
            raise target.refuse(f"directory {shown!r} does not exist")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise target.refuse(f"cannot write {given!r}: directory {str(parent)!r} is not writable")
        target.path = final

    def _check_inputs(self) -> None:
        for given, what in self._inputs:
            try:
                st = os.stat(given)
            except OSError:
                continue  # not a file (a built-in scenario's name): cannot be overwritten
            inode = (st.st_dev, st.st_ino)
            real = Path(os.path.realpath(given))
            for target in self._targets:
                if target.path is not None and (target.inode == inode
                                                or target.path == real):
                    raise target.refuse(f"{target.given!r} is an input of this run ({what}); ltlplan "
                                        "never writes over an input")

    # -- staging -----------------------------------------------------------------------------------

    def _staging(self, target: Target) -> Path:
        if not self._prepared:
            raise RuntimeError("Outputs.prepare() must run before an output is written")
        if target.staged:
            raise RuntimeError(f"{target.option} {target.given!r} written twice")
        target.staged = True
        assert target.tmp is not None or target.stdout
        return target.tmp  # type: ignore[return-value]

    def write_text(self, target: Target, text: str) -> None:
        """Stage ``text`` as the content of ``target``."""
        if target.stdout:
            self._staging(target)
            target.text = text
            return
        self.write_with(target, lambda tmp: tmp.write_text(text))

    def write_json(self, target: Target, document: dict[str, Any]) -> None:
        """Stage a JSON document; it is rendered at :meth:`commit`, with the commit's extra keys added."""
        self._staging(target)
        target.document = document

    def write_with(self, target: Target, writer: Callable[[Path], object]) -> None:
        """Stage ``target`` by calling ``writer(tmp_path)``, which must write the whole file there."""
        tmp = self._staging(target)
        try:
            writer(tmp)
        except OSError as exc:
            raise target.refuse(f"cannot write {target.given!r} ({exc.strerror or exc})") from None

    def write_group(self, targets: Mapping[str, Target], writer: Callable[[dict[str, Path]], object]) -> None:
        """Stage a group written by one call (``--prism``): ``writer({key: tmp_path})``."""
        paths = {key: self._staging(t) for key, t in targets.items()}
        try:
            writer(paths)
        except OSError as exc:
            first = next(iter(targets.values()))
            raise first.refuse(f"cannot write {first.given!r} ({exc.strerror or exc})") from None

    def write_figure(self, target: Target, draw: Callable[[Any], object],
                     figsize: tuple[float, float] = (6, 6)) -> None:
        """Stage a matplotlib figure drawn by ``draw(ax)``, in the format of the target's suffix."""
        from matplotlib.figure import Figure  # not pyplot: no global figure or backend state

        fig = Figure(figsize=figsize)
        ax = fig.subplots()
        draw(ax)
        fig.tight_layout()
        fmt = Path(target.given).suffix.lstrip(".").lower()
        self.write_with(target, lambda tmp: fig.savefig(tmp, dpi=150, format=fmt))

    # -- committing --------------------------------------------------------------------------------

    def commit(self, json_extra: Mapping[str, Any] | None = None) -> None:
        """Render the JSON documents (adding ``json_extra``), then rename every output into place.

        Raises OutputError when a staged output cannot be written (a full disk) or a target changed
        into something that is not a regular file since :meth:`prepare`; then nothing is renamed.
        """
        extra = dict(json_extra or {})
        for target in self._targets:
            if not target.staged:
                raise RuntimeError(f"{target.option} {target.given!r} was declared but never written")
            if target.document is not None:
                document = {**target.document, **extra}
                if target.stdout:
                    target.text = json_text(document)
                else:
                    assert target.tmp is not None
                    try:
                        with open(target.tmp, "w", encoding="utf-8") as fh:
                            for chunk in json_chunks(document):
                                fh.write(chunk)
                    except OSError as exc:
                        raise target.refuse(f"cannot write {target.given!r} ({exc.strerror})") from None
        files = [t for t in self._targets if not t.stdout]
        for target in files:
            assert target.path is not None
            try:
                st = os.stat(target.path)
            except FileNotFoundError:
                continue
            if not stat.S_ISREG(st.st_mode):
                raise target.refuse(f"{target.given!r} became {_kind(st.st_mode)} during the run; not "
                                    "replaced")
        with _interrupts_ignored():
            for target in files:
                assert target.tmp is not None and target.path is not None
                try:
                    os.replace(target.tmp, target.path)
                except OSError as exc:
                    raise target.refuse(f"cannot write {target.given!r} ({exc.strerror})") from None
                target.tmp = None
            self._committed = True
        for target in self._targets:
            if target.stdout and target.text is not None:
                write_stdout(target.text)

    def given_paths(self) -> list[str]:
        """The declared outputs as the user named them."""
        return [t.given for t in self._targets]

    def withdraw(self) -> None:
        """Give up every declared output (the run has nothing to write): :meth:`commit` then does nothing."""
        self.discard()
        self._targets.clear()

    def discard(self) -> None:
        """Remove every temporary file, and the directories this run created (if still empty)."""
        for target in self._targets:
            if target.tmp is not None:
                target.tmp.unlink(missing_ok=True)
                target.tmp = None
        for directory in reversed(self._created_dirs):
            with suppress(OSError):  # not empty: something else was put there meanwhile
                directory.rmdir()
        self._created_dirs.clear()

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if not self._committed:
            with _interrupts_ignored():  # a second Ctrl-C must not stop the clean-up half way
                self.discard()


def json_chunks(document: Mapping[str, Any]) -> Iterator[str]:
    """The text of a JSON document, in pieces, ending in a newline.

    A document whose values have a ``json_chunks(indent)`` method (the grid arrays of ``mdp --json``,
    :class:`ltlplan.mdp.jsonout.GridRows`) is streamed: one top-level key per line, those values row by row
    and every other value by ``json.dumps`` on one line. Any other document is ``json.dumps(document,
    indent=1)``, as it always was. NaN and infinities are refused either way (``allow_nan=False``).
    """
    if not any(hasattr(v, "json_chunks") for v in document.values()):
        yield json.dumps(document, indent=1, allow_nan=False) + "\n"
        return
    separator = "{\n "
    for key, value in document.items():
        yield separator + json.dumps(key) + ": "
        if hasattr(value, "json_chunks"):
            yield from value.json_chunks(" ")
        else:
            yield json.dumps(value, allow_nan=False)
        separator = ",\n "
    yield "\n}\n"


def json_text(document: Mapping[str, Any]) -> str:
    """The whole text of :func:`json_chunks`."""
    return "".join(json_chunks(document))


def write_stdout(text: str) -> None:
    """Write ``text`` to standard output, raising BrokenPipeError if its reader goes away meanwhile.

    One large ``write`` to a pipe whose reader exits part way (``| head -c 10``) returns a short count
    rather than failing, and Python's buffered stream then drops the rest silently; writing the bytes
    in chunks with ``os.write`` sees the short count and the next chunk fails with EPIPE, so the error
    boundary reports exit status 141 whatever the size ([spec §10]).
    """
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError, io.UnsupportedOperation):   # a captured stream (tests)
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    sys.stdout.flush()
    data = memoryview(text.encode(sys.stdout.encoding or "utf-8"))
    while data:
        written = os.write(fd, data[:_STDOUT_CHUNK])
        data = data[written:]


_STDOUT_CHUNK = 1 << 16
