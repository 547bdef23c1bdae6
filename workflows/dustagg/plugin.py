"""Where the compiled LAMMPS plugin lives, and LAMMPS instances that have it loaded.

The plugin library ``dustaggplugin.so`` is built by the top-level ``CMakeLists.txt`` and
installed into this package's ``lib/`` folder by ``pip install .``. It is published through the
``lammps.plugins`` entry point (see ``pyproject.toml``), so the wheel's ``lmp`` finds it on its
own; the ``lammps`` Python module does not read that entry point, so :func:`new_lammps`
loads the plugin explicitly.

Set ``DUSTAGG_PLUGIN_DIR`` to use a plugin built elsewhere (for example against a site LAMMPS).

Beside the library, ``lammps-version.txt`` names the ``lammps`` wheel it was compiled against
(written by CMake; empty for a build against ``LAMMPS_HEADERS``). A different installed wheel is
refused with :class:`LammpsVersionError` when the plugin is looked up (``lmp``'s entry point) or
loaded (:func:`new_lammps`): a plugin compiled against other LAMMPS headers would load and give
wrong results or crash.
"""

from __future__ import annotations

import functools
import os
from importlib import resources
from pathlib import Path

PLUGIN_NAME = "dustaggplugin.so"
VERSION_FILE = "lammps-version.txt"


class LammpsVersionError(RuntimeError):
    """The installed LAMMPS is not the one the plugin was compiled against."""


def _find_dir() -> str:
    env = os.environ.get("DUSTAGG_PLUGIN_DIR")
    if env:
        return env
    # an editable install spreads the package over the source tree and site-packages
    candidate = resources.files("dustagg").joinpath("lib", PLUGIN_NAME)
    if candidate.is_file():
        return str(Path(str(candidate)).parent)
    return str(Path(__file__).resolve().parent / "lib")


def built_for(folder: str | os.PathLike | None = None) -> str | None:
    """Version of the ``lammps`` wheel the plugin in ``folder`` was compiled against, or
    ``None`` where unknown (a build against ``LAMMPS_HEADERS``, or no record)."""
    path = Path(folder if folder is not None else _find_dir()) / VERSION_FILE
    try:
        text = path.read_text().strip()
    except OSError:
        return None
    return text or None


@functools.lru_cache(maxsize=None)
def installed_lammps() -> str | None:
    """Version of the installed ``lammps`` distribution (``None`` if it is not a wheel); read
    once per process (the metadata lookup costs ~3 ms, and a campaign opens LAMMPS per chunk)."""
    from importlib import metadata

    try:
        return metadata.version("lammps")
    except metadata.PackageNotFoundError:
        return None


def check_lammps_version(folder: str | os.PathLike | None = None) -> None:
    """Raise :class:`LammpsVersionError` if the installed ``lammps`` wheel differs from the one
    the plugin was compiled against (no check where either is unknown)."""
    want = built_for(folder)
    have = installed_lammps()
    if want and have and want != have:
        raise LammpsVersionError(
            f"dustagg: the LAMMPS plugin was compiled against lammps=={want} but lammps=={have} "
            f"is installed; reinstall one of them (pip install lammps=={want}, or rebuild the "
            "plugin against the installed LAMMPS: pip install --force-reinstall --no-deps dustagg "
            "from its source)"
        )


def plugin_dir() -> str:
    """Folder holding ``dustaggplugin.so`` (entry point of the ``lammps.plugins`` group).

    Raises
    ------
    LammpsVersionError
        If the installed LAMMPS wheel is not the one the plugin was compiled against.
    """
    folder = _find_dir()
    check_lammps_version(folder)
    return folder


def plugin_file() -> Path:
    """Full path of the plugin library; raises ``FileNotFoundError`` with a fix if absent."""
    path = Path(plugin_dir()) / PLUGIN_NAME
    if not path.is_file():
        raise FileNotFoundError(
            f"dustagg: LAMMPS plugin {path} not found; build it with `scripts/setup.sh` "
            "(or `pip install .`), or point DUSTAGG_PLUGIN_DIR at the folder holding "
            f"{PLUGIN_NAME}"
        )
    return path


@functools.lru_cache(maxsize=None)
def _preload_mpi():
    """Load the ``mpich`` wheel's libmpi globally, so liblammps finds it without
    ``LD_LIBRARY_PATH`` (the wheel's own ``lmp`` launcher does the same); once per process."""
    import ctypes
    from importlib import metadata

    try:
        libs = [p for p in metadata.files("mpich") or [] if "libmpi.so.12" in str(p)]
    except metadata.PackageNotFoundError:
        return
    if libs:
        ctypes.CDLL(str(libs[0].locate()), mode=ctypes.RTLD_GLOBAL)


def new_lammps(args=None, comm=None, screen=False, log=None):
    """Start a LAMMPS instance (Python module) with the plugin loaded.

    Parameters
    ----------
    args : list of str, optional
        Extra command-line arguments for LAMMPS.
    comm : mpi4py communicator, optional
        Communicator for the instance (for ensembles); default is MPI_COMM_WORLD.
    screen : bool
        Echo LAMMPS output to the terminal (default: quiet).
    log : str or None
        Log file name; ``None`` disables the log file.
    """
    check_lammps_version()
    _preload_mpi()
    from lammps import lammps

    cmdargs = list(args or [])
    if not screen:
        cmdargs += ["-screen", "none"]
    cmdargs += ["-log", log if log else "none"]
    lmp = lammps(cmdargs=cmdargs, comm=comm) if comm is not None else lammps(cmdargs=cmdargs)
    # `import lammps` puts the entry point's folder on LAMMPS_PLUGIN_PATH, so the plugin is
    # usually loaded already (and inherited by later instances); load it only if it is not
    if not lmp.has_style("pair", "jkr/dt"):
        lmp.command(f"plugin load {plugin_file()}")
    return lmp


_CODE_VERSION: dict | None = None


def code_version() -> dict:
    """What code produced a result, for the records: the package version, the git commit of
    the source tree (``None`` outside a git checkout) and whether it had uncommitted changes,
    and the SHA-256 (first 16 hex digits) of the plugin library actually loaded, which
    identifies the compiled physics even where the tree's state is unknown. Computed once per
    process."""
    global _CODE_VERSION
    if _CODE_VERSION is None:
        import hashlib
        import subprocess

        from . import __version__

        src = Path(__file__).resolve().parent
        commit, dirty = None, None
        try:
            commit = subprocess.run(["git", "-C", str(src), "rev-parse", "HEAD"],
                                    capture_output=True, text=True, timeout=10,
                                    check=True).stdout.strip() or None
            status = subprocess.run(["git", "-C", str(src), "status", "--porcelain",
                                     "--untracked-files=no"], capture_output=True, text=True,
                                    timeout=10, check=True).stdout
            dirty = bool(status.strip())
        except (OSError, subprocess.SubprocessError):
            pass
        try:
            digest = hashlib.sha256(plugin_file().read_bytes()).hexdigest()[:16]
        except (OSError, LammpsVersionError):
            digest = None
        _CODE_VERSION = {"package": __version__, "git_commit": commit, "git_dirty": dirty,
                         "plugin_sha256": digest}
    return dict(_CODE_VERSION)
