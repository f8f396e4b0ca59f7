"""The package's build step: what `pip install .` needs beyond pure Python.

- protocol/brickrl.dbc, the protocol's one source file, is copied into the
  package (brickrl/protocol/brickrl.dbc) so an installed brickrl reads it
  through importlib.resources;
- the host C pieces, the emulated brick (brick_emu) and the two shared
  libraries (libbrick.so, libqcore.so), are compiled from firmware/ into
  brickrl/_native/, after protocol/gen.py has generated the brick's message
  headers from the DBC (cantools: a build requirement in pyproject.toml);
- brickrl_sim-gym.pth registers the light room with Gymnasium when Gymnasium
  is imported (Gymnasium 1.x reads no plugin entry points);
- two top-level packages and nothing else: brickrl (host/brickrl) and
  brickrl_sim (the folder sim/), so no generic name lands in site-packages.

The source lists come from firmware/Makefile, so the package and `make host`
build the same files. An editable install (`pip install -e .`) builds
nothing: a checkout uses make's build/host and the repository's DBC.
The RCX and ARM cross builds stay with make.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

from setuptools import Distribution, find_packages, setup
from setuptools.command.bdist_wheel import bdist_wheel
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
FIRMWARE = HERE / "firmware"
NATIVE = "brickrl/_native"


def make_vars(makefile: Path) -> dict[str, str]:
    """The `NAME := value` assignments of a Makefile, $(NAME)s expanded."""
    text = re.sub(r"\\\n", " ", makefile.read_text())
    out: dict[str, str] = {}
    for line in text.splitlines():
        m = re.match(r"^([A-Z_]+)\s*:=\s*(.*)$", line)
        if m:
            out[m.group(1)] = re.sub(
                r"\$\(([A-Z_]+)\)", lambda v: out.get(v.group(1), ""), m.group(2)
            ).strip()
    return out


def _editable(cmd: object) -> bool:
    return bool(getattr(cmd, "editable_mode", False) or getattr(cmd, "inplace", False))


class BuildNative(build_ext):
    """Compiles the emulator and the two libraries into brickrl/_native."""

    def run(self) -> None:
        if _editable(self):
            return
        out = Path(self.build_lib) / NATIVE
        out.mkdir(parents=True, exist_ok=True)
        v = make_vars(FIRMWARE / "Makefile")
        cc = shlex.split(os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc")[:1] or ["cc"]
        if shutil.which(cc[0]) is None:
            raise SystemExit(
                f"brickrl needs a C compiler to build its emulator and libraries: {cc[0]} not found "
                "(on Debian: apt-get install gcc; or set CC)"
            )
        with tempfile.TemporaryDirectory(prefix="brickrl-gen-") as gen:
            subprocess.run([sys.executable, str(HERE / "protocol" / "gen.py"), gen], check=True)
            inc = [f"-I{FIRMWARE / d}" for d in ("core", "hal", "app", "proto", "port/host", "port/rcx")]
            # No -Werror and no sanitizers: an installed tool must build with
            # whatever compiler the user has; `make host` keeps the strict build.
            # -s: stripped, as a published wheel's programs are (symbols are
            # for the checkout's debug builds)
            flags = ["-std=c99", "-O2", "-Wall", "-s", *inc, f"-I{gen}"]
            jobs = [
                ("brick_emu", v["EMU_SRC"], []),
                ("libbrick.so", v["BRICK_LIB_SRC"], ["-fPIC", "-shared"]),
                ("libqcore.so", v["HOST_LIB_SRC"], ["-fPIC", "-shared"]),
            ]
            for name, srcs, extra in jobs:
                files = [str(FIRMWARE / s) for s in srcs.split()]
                cmd = [*cc, *flags, *extra, *files, "-o", str(out / name)]
                print(f"brickrl: building {name}", flush=True)
                subprocess.run(cmd, check=True)

    def get_outputs(self) -> list[str]:
        out = Path(self.build_lib) / NATIVE
        return [str(out / n) for n in ("brick_emu", "libbrick.so", "libqcore.so")]


class BuildPy(build_py):
    """Copies the DBC into the package and puts the Gymnasium hook's .pth beside it."""

    def run(self) -> None:
        super().run()
        if _editable(self):
            return
        lib = Path(self.build_lib)
        shutil.copyfile(HERE / "protocol" / "brickrl.dbc", lib / "brickrl" / "protocol" / "brickrl.dbc")
        shutil.copyfile(HERE / "sim" / "brickrl_sim-gym.pth", lib / "brickrl_sim-gym.pth")


class NativeDistribution(Distribution):
    """A platform wheel: it carries compiled programs."""

    def has_ext_modules(self) -> bool:
        return True


class PlatformWheel(bdist_wheel):
    """py3-none-PLATFORM: the programs and libraries are loaded by ctypes or
    run as processes, never as extension modules, so any Python 3 ABI will do."""

    def get_tag(self) -> tuple[str, str, str]:
        _, _, plat = super().get_tag()
        return "py3", "none", plat

    def run(self) -> None:
        super().run()
        repair(Path(self.dist_dir))


def repair(dist: Path) -> None:
    """auditwheel repair: linux_x86_64 cannot be published; the manylinux tag
    auditwheel finds (the glibc our programs need, nothing else outside
    libc) can. The repaired wheel replaces the original, so the build
    backend hands on that one."""
    for wheel in dist.glob("brickrl-*-linux_*.whl"):
        try:
            import auditwheel  # noqa: F401  (a build requirement)
        except ImportError:
            print("brickrl: auditwheel is missing, the wheel keeps its linux tag", flush=True)
            return
        with tempfile.TemporaryDirectory(prefix="brickrl-wheel-") as out:
            subprocess.run(
                [sys.executable, "-m", "auditwheel", "repair", "--wheel-dir", out, str(wheel)], check=True
            )
            (fixed,) = Path(out).glob("*.whl")
            shutil.move(str(fixed), dist / fixed.name)
        wheel.unlink()


PACKAGES = find_packages("host") + ["brickrl_sim", *("brickrl_sim." + p for p in find_packages("sim"))]

setup(
    packages=PACKAGES,
    package_dir={"": "host", "brickrl_sim": "sim"},
    distclass=NativeDistribution,
    cmdclass={"build_ext": BuildNative, "build_py": BuildPy, "bdist_wheel": PlatformWheel},
)
