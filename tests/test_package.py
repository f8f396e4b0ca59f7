"""brickrl as a package: the sdist, a wheel built from it, and that wheel in
a fresh venv outside the repository, with nothing of the checkout on its
paths, training on defaults."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tarfile
import time
import zipfile
from pathlib import Path

import pytest

from brickrl.paths import ROOT

# one wheel built and installed for the module, on one worker (pytest-xdist --dist loadgroup)
pytestmark = pytest.mark.xdist_group("package")

# What a checkout has that a package must not need (or that another agent's
# build may be writing while this runs).
SKIP = {".venv", "build", "runs", ".git", ".hypothesis", ".pytest_cache", ".ruff_cache", "plots", "dist"}


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float = 300) -> subprocess.CompletedProcess:
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        pytest.fail(
            f"{' '.join(cmd)} exited {p.returncode}\nstdout:\n{p.stdout[-3000:]}\nstderr:\n{p.stderr[-3000:]}"
        )
    return p


def _clean_env(home: Path) -> dict[str, str]:
    """No BRICKRL_BUILD (the Makefile exports it), no PYTHONPATH, no venv."""
    env = {k: v for k, v in os.environ.items() if k not in ("BRICKRL_BUILD", "PYTHONPATH", "VIRTUAL_ENV")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    env["MPLCONFIGDIR"] = str(home / "mpl")
    return env


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, dict[str, str], Path]:
    tmp = tmp_path_factory.mktemp("package")
    src = tmp / "src"
    shutil.copytree(
        ROOT,
        src,
        ignore=lambda d, names: [
            n for n in names if n in SKIP or n == "__pycache__" or n.endswith((".egg-info", ".pyc"))
        ],
    )
    env = _clean_env(tmp)
    try:
        import build  # noqa: F401
    except ImportError:
        pytest.fail("the `build` package is missing: pip install -e '.[dev]' (scripts/install-deps.sh does)")
    # With no --sdist/--wheel, build makes the sdist and then the wheel from it.
    dist = tmp / "dist"
    _run([sys.executable, "-m", "build", "--outdir", str(dist), str(src)], tmp, env, timeout=600)
    (wheel,) = dist.glob("brickrl-*.whl")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], tmp, env)
    _run([str(venv / "bin" / "pip"), "install", "-q", str(wheel)], tmp, env, timeout=600)
    work = tmp / "work"
    work.mkdir()
    return venv / "bin", work, env, dist


def test_sdist_carries_the_firmware_and_the_protocol(
    installed: tuple[Path, Path, dict[str, str], Path],
) -> None:
    dist = installed[3]
    (sdist,) = dist.glob("brickrl-*.tar.gz")
    with tarfile.open(sdist) as t:
        names = {n.split("/", 1)[1] for n in t.getnames() if "/" in n}
    for need in (
        "protocol/brickrl.dbc",
        "protocol/gen.py",
        "firmware/Makefile",
        "firmware/port/host/emu_main.c",
        "firmware/core/qcore.c",
        "setup.py",
        "sim/lightroom/rooms/default.toml",
    ):
        assert need in names, f"the sdist lacks {need}"


def test_wheel_carries_the_dbc_rooms_and_c_pieces(installed: tuple[Path, Path, dict[str, str], Path]) -> None:
    dist = installed[3]
    (wheel,) = dist.glob("brickrl-*.whl")
    # compiled programs: platform-specific; loaded by ctypes or run, never imported: any Python 3
    assert "-py3-none-" in wheel.name and "-py3-none-any" not in wheel.name, wheel.name
    with zipfile.ZipFile(wheel) as z:
        info = {i.filename: i for i in z.infolist()}
    for need in (
        "brickrl/protocol/brickrl.dbc",
        "brickrl_sim/lightroom/rooms/default.toml",
        "brickrl_sim/lightroom/rooms/small.toml",
        "brickrl/_native/libbrick.so",
        "brickrl/_native/libqcore.so",
        "brickrl_sim-gym.pth",
    ):
        assert need in info, f"the wheel lacks {need}"
    # nothing generic at the top of site-packages: two packages, the hook's .pth, the metadata
    top = {n.split("/", 1)[0] for n in info}
    names = {t for t in top if not t.endswith(".dist-info")}
    assert names == {"brickrl", "brickrl_sim", "brickrl_sim-gym.pth"}, top
    emu = info["brickrl/_native/brick_emu"]
    assert (emu.external_attr >> 16) & 0o111, "brick_emu must be executable"


def _section_names(elf: bytes) -> set[str]:
    """An ELF64 little-endian file's section names (enough to see .symtab)."""
    assert elf[:6] == b"\x7fELF\x02\x01", "not an ELF64 little-endian file"
    shoff = int.from_bytes(elf[0x28:0x30], "little")
    size, count, names_at = (int.from_bytes(elf[o : o + 2], "little") for o in (0x3A, 0x3C, 0x3E))
    heads = [elf[shoff + i * size : shoff + (i + 1) * size] for i in range(count)]
    table = heads[names_at]
    strings = elf[int.from_bytes(table[0x18:0x20], "little") :]
    return {strings[int.from_bytes(h[0:4], "little") :].split(b"\0", 1)[0].decode() for h in heads}


def test_the_wheel_could_be_published(installed: tuple[Path, Path, dict[str, str], Path]) -> None:
    """A manylinux tag (auditwheel repair in the build), full metadata, the
    licence, stripped programs."""
    dist = installed[3]
    (wheel,) = dist.glob("brickrl-*.whl")
    assert "-py3-none-manylinux_" in wheel.name and wheel.name.endswith("_x86_64.whl"), wheel.name
    with zipfile.ZipFile(wheel) as z:
        meta = z.read("brickrl-0.1.0.dist-info/METADATA").decode()
        names = z.namelist()
        natives = {n: z.read(n) for n in names if n.startswith("brickrl/_native/") and not n.endswith("/")}
    need = ("License-Expression: MIT", "Description-Content-Type: text/markdown", "Requires-Python: >=3.11")
    for line in need:
        assert line in meta, line
    assert "Classifier: Operating System :: POSIX :: Linux" in meta and "Keywords: lego" in meta
    assert "## Five minutes" in meta, "the README is the long description"
    assert "brickrl-0.1.0.dist-info/licenses/LICENSE" in names
    assert set(natives) >= {"brickrl/_native/brick_emu", "brickrl/_native/libbrick.so"}
    for name, elf in natives.items():
        assert ".symtab" not in _section_names(elf), f"{name} is not stripped"


def test_installed_brickrl_trains_on_defaults(installed: tuple[Path, Path, dict[str, str], Path]) -> None:
    bin_, work, env, _ = installed
    brickrl = str(bin_ / "brickrl")
    help_ = _run([brickrl, "--help"], work, env).stdout
    assert "train" in help_ and "emulate" in help_
    version = _run([brickrl, "--version"], work, env).stdout
    assert version.split() == ["brickrl", "0.1.0"]
    # the installed package, not the checkout, and its own C pieces
    where = _run(
        [str(bin_ / "python"), "-c", "import brickrl.paths as p; print(p.host_binary('brick_emu'))"],
        work,
        env,
    ).stdout.strip()
    assert str(ROOT) not in where and "site-packages/brickrl/_native" in where, where
    out = _run([brickrl, "train", "--steps", "2000", "--out", "runs"], work, env, timeout=300).stdout
    (log,) = (work / "runs").glob("default-*/tables.qlog")
    assert str(log.relative_to(work)) in out, "the run's log path, whole, in the piped output"
    assert (log.parent / "learning-curve.png").stat().st_size > 10_000
    text = _run([brickrl, "inspect", str(log)], work, env).stdout
    assert "greedy" in text and "shape 24 states x 9 actions" in text
    doc = json.loads(_run([brickrl, "inspect", "--json", str(log)], work, env).stdout)
    assert (doc["n_states"], doc["n_actions"]) == (24, 9)


def test_gymnasium_finds_the_light_room_with_no_import(
    installed: tuple[Path, Path, dict[str, str], Path],
) -> None:
    bin_, work, env, _ = installed
    code = (
        "import json, sys\n"
        "assert not {'brickrl_sim.lightroom', 'gymnasium', 'numpy'} & set(sys.modules)  # light start-up\n"
        "import gymnasium as gym\n"
        "env = gym.make('lightroom/LightRoom-v0', render_mode='rgb_array')\n"
        "obs, _ = env.reset(seed=1)\n"
        "v = gym.make_vec('lightroom/LightRoom-v0', num_envs=4, vectorization_mode='vector_entry_point')\n"
        "print(json.dumps([env.spec.max_episode_steps, env.render().shape, obs.shape, type(v).__name__]))\n"
    )
    out = json.loads(_run([str(bin_ / "python"), "-c", code], work, env).stdout.splitlines()[-1])
    assert out == [600, [200, 300, 3], [4], "LightRoomVectorEnv"]


def test_installed_c_libraries_serve_the_other_backends(
    installed: tuple[Path, Path, dict[str, str], Path],
) -> None:
    bin_, work, env, _ = installed
    brickrl = str(bin_ / "brickrl")
    argv = ["train", "--backend", "in-process", "--room", "small", "--steps", "1000", "--curve-seeds", "0"]
    doc = json.loads(_run([brickrl, *argv, "--eval-starts", "20", "--out", "ip", "--json"], work, env).stdout)
    assert Path(work / doc["log"]).exists() and 0 <= doc["scores"]["final"]["success_rate"] <= 1
    # the C core through libqcore.so (the cliff exits 1 when its greedy path misses the goal)
    p = subprocess.run(
        [brickrl, "train", "--task", "cliff", "--episodes", "150", "--out", "cliff", "--quiet"],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode in (0, 1) and "with the C core" in p.stdout, p.stderr
    assert list((work / "cliff").glob("cliff-*/table.json"))


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_installed_train_and_emulate_stop_cleanly(
    installed: tuple[Path, Path, dict[str, str], Path], sig: int, code: int
) -> None:
    """The installed brickrl, stopped as a terminal or a service manager
    stops it: one line, the signal's exit code, no brick_emu left, no
    temporary key folder left (tests/test_stops.py does the same on the
    checkout)."""
    from tests.test_stops import _emu_of, _gone

    bin_, work, env, _ = installed
    env = env | {"HOME": str(work / f"home-{sig}")}
    out = work / f"stops-{sig}"
    argv = ["train", "--room", "small", "--steps", "400000", "--curve-seeds", "0", "--out", str(out)]
    argv.append("--quiet")
    for args, last in ((argv, "brickrl train: stopped at step "), (["emulate"], "stopped after ")):
        p = subprocess.Popen(
            [str(bin_ / "brickrl"), *args],
            cwd=work,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        emu, key_dir = _emu_of(p.pid)
        deadline = time.monotonic() + 60
        while args[0] == "train" and not list(out.glob("*/tables.qlog")) and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(1.0)  # under way: the brick learning, or serving its link
        os.killpg(p.pid, sig)
        so, se = p.communicate(timeout=30)
        assert p.returncode == code, se
        assert "Traceback" not in se, se
        assert (se if args[0] == "train" else so).strip().splitlines()[-1].startswith(last), (so, se)
        assert _gone(emu), f"{args[0]}: brick_emu left running"
        assert not key_dir.exists(), f"{args[0]}: its temporary key folder was left"


def test_installed_cantools_decodes_a_log_the_installed_package_wrote(
    installed: tuple[Path, Path, dict[str, str], Path],
) -> None:
    bin_, work, env, _ = installed
    code = (
        "from pathlib import Path\n"
        "from brickrl.protocol import defs\n"
        "from brickrl.protocol.loopback import open_link\n"
        "with open_link('pty', log=Path('traffic.log')) as link:\n"
        "    link.client.ping(); link.client.control('stop'); link.client.dump_table()\n"
        "print(defs.DBC_PATH)\n"
    )
    dbc = _run([str(bin_ / "python"), "-c", code], work, env).stdout.strip().splitlines()[-1]
    assert str(ROOT) not in dbc and "site-packages" in dbc, dbc
    log = (work / "traffic.log").read_text()
    out = subprocess.run(
        [str(bin_ / "python"), "-m", "cantools", "decode", "--no-strict", dbc],
        input=log,
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert "Pong(" in out.stdout and "status: ok" in out.stdout and "DownChunk(" in out.stdout
    assert "Wrong data size" not in out.stdout
