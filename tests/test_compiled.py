"""Start-up of the compiled engine: where the cache lives, the announced first compile, workers.

The end-to-end check (a read-only install compiles into the user's cache,
announces it once, and the second run loads the cache) compiles every
kernel from scratch, about 20 s: it runs with ``COVPROOF_COMPILE_TEST=1``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from covproof.model import compiled

MESSAGE = "compiling the engine once, about"


@pytest.fixture
def no_cache_env(monkeypatch: pytest.MonkeyPatch) -> None:
    # set first, so that the undo removes what cache_dir() sets (numba reads it
    # when it loads, and a leaked folder would make the session compile anew)
    monkeypatch.setenv("NUMBA_CACHE_DIR", "unset")
    monkeypatch.delenv("NUMBA_CACHE_DIR")


def test_the_cache_sits_beside_the_package_when_its_folder_is_writable(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, no_cache_env: None
) -> None:
    monkeypatch.setattr(compiled, "HERE", tmp_path)
    assert compiled.cache_dir() == tmp_path / "__pycache__"
    assert "NUMBA_CACHE_DIR" not in os.environ


def test_a_read_only_install_caches_in_the_user_cache_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, no_cache_env: None
) -> None:
    package = tmp_path / "site" / "covproof" / "model"
    package.mkdir(parents=True)
    monkeypatch.setattr(compiled, "HERE", package)
    # (chmod does not stop root, who runs CI: ask the writability test instead)
    monkeypatch.setattr(compiled, "is_writable", lambda folder: package not in folder.parents)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    chosen = compiled.cache_dir()
    assert chosen == tmp_path / "cache" / "covproof" / "numba"
    assert chosen.is_dir()
    assert os.environ["NUMBA_CACHE_DIR"] == str(chosen)  # read by numba when it loads


def test_an_explicit_cache_folder_wins(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert compiled.cache_dir() == tmp_path / "mine"


def test_the_first_compile_is_announced_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    stamp = tmp_path / "covproof-kernels.stamp"
    monkeypatch.setattr(compiled, "stamp_path", lambda folder: stamp)
    compiled.kernels()
    assert MESSAGE in capsys.readouterr().err
    assert stamp.exists()
    compiled.kernels()
    assert capsys.readouterr().err == ""


def test_a_read_only_install_without_a_usable_home_caches_in_the_temporary_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, no_cache_env: None
) -> None:
    # a service account or container user whose home is missing: no traceback
    package = tmp_path / "site" / "covproof" / "model"
    monkeypatch.setattr(compiled, "HERE", package)
    real = compiled.is_writable
    monkeypatch.setattr(compiled, "is_writable", lambda f: package not in f.parents and real(f))
    monkeypatch.setenv("XDG_CACHE_HOME", "/proc/no-such-home")
    monkeypatch.setattr(compiled.tempfile, "tempdir", str(tmp_path / "tmp"))
    chosen = compiled.cache_dir()
    assert chosen == tmp_path / "tmp" / f"covproof-numba-{os.getuid()}" and chosen.is_dir()
    assert os.environ["NUMBA_CACHE_DIR"] == str(chosen)


def test_with_no_writable_folder_at_all_the_cache_gets_a_fresh_temporary_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, no_cache_env: None
) -> None:
    monkeypatch.setattr(compiled, "is_writable", lambda folder: False)
    monkeypatch.setattr(compiled.tempfile, "tempdir", str(tmp_path))
    chosen = compiled.cache_dir()
    assert chosen.parent == tmp_path and chosen.name.startswith("covproof-numba-")
    assert chosen.is_dir()


def test_the_stamp_changes_with_the_kernel_sources_and_numba(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import numba

    for name in compiled.KERNEL_SOURCES:
        (tmp_path / name).write_bytes((compiled.HERE / name).read_bytes())
    monkeypatch.setattr(compiled, "HERE", tmp_path)
    first = compiled.stamp_path(tmp_path)
    assert first.name.startswith("covproof-kernels-") and first.name.endswith(".stamp")
    assert compiled.stamp_path(tmp_path) == first
    kernel = tmp_path / compiled.KERNEL_SOURCES[-1]
    kernel.write_bytes(kernel.read_bytes() + b"\n")
    edited = compiled.stamp_path(tmp_path)
    assert edited != first  # an edited kernel is compiled (and announced) again
    monkeypatch.setattr(numba, "__version__", numba.__version__ + ".post1")
    assert compiled.stamp_path(tmp_path) not in (first, edited)  # so is a new numba


def test_a_campaign_compiles_before_it_spawns_workers(monkeypatch: pytest.MonkeyPatch) -> None:
    import covproof.model
    from covproof.campaign import executors

    class Prepared(Exception):
        pass

    def prepare() -> bool:
        raise Prepared

    monkeypatch.setattr(covproof.model, "prepare_engine", prepare)
    spawned = []
    monkeypatch.setattr(executors.LocalExecutor, "_new_pool", lambda self: spawned.append(1))
    with pytest.raises(Prepared):
        executors.LocalExecutor(2)
    assert spawned == []


@pytest.mark.slow
@pytest.mark.skipif(
    not os.environ.get("COVPROOF_COMPILE_TEST"),
    reason="compiles every kernel from scratch (about 20 s): set COVPROOF_COMPILE_TEST=1",
)
def test_a_read_only_install_runs_and_compiles_once(tmp_path: Path) -> None:
    """Install covproof into a folder the running user cannot write, run figure4 twice."""
    repo = Path(__file__).resolve().parents[1]
    base = Path(tempfile.mkdtemp(prefix="covproof-ro-"))
    try:
        site, home = base / "site", base / "home"
        subprocess.run(
            [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", site, repo],
            check=True,
            capture_output=True,
        )
        home.mkdir()
        env = {**os.environ, "PYTHONPATH": str(site), "HOME": str(home)}
        env.pop("NUMBA_CACHE_DIR", None)
        env.pop("XDG_CACHE_HOME", None)
        code = (
            "from covproof.model import figure4, simulate; from covproof.params import Params;"
            "import covproof; p = Params(); t = simulate(p, figure4(p));"
            "print(covproof.__file__, t.events[-1].kind)"
        )
        if os.geteuid() == 0:
            # root writes through permissions: mount the install read-only in a
            # private mount namespace instead
            argv = [
                "unshare",
                "-m",
                "sh",
                "-c",
                'mount --bind "$0" "$0" && mount -o remount,ro,bind "$0" && exec "$1" -c "$2"',
                str(site),
                sys.executable,
                code,
            ]
            probe = subprocess.run(["unshare", "-m", "true"], capture_output=True, check=False)
            if probe.returncode != 0:
                pytest.skip("root without mount namespaces: cannot make the install read-only")
        else:
            argv = [sys.executable, "-c", code]
            for root, dirs, _ in os.walk(site):
                for d in dirs:
                    os.chmod(Path(root) / d, 0o555)

        def run() -> subprocess.CompletedProcess[str]:
            return subprocess.run(
                argv, cwd=base, env=env, capture_output=True, text=True, check=False
            )

        first = run()
        assert first.returncode == 0, first.stderr
        assert first.stdout.startswith(str(site)) and first.stdout.split()[-1] == "finish"
        assert MESSAGE in first.stderr
        cache = home / ".cache" / "covproof" / "numba"
        assert any(cache.rglob("*.nbi")), "numba's index files are in the user cache"
        assert not any(site.rglob("*.nbi")), "nothing was written into the install"
        second = run()
        assert second.returncode == 0 and MESSAGE not in second.stderr, second.stderr
    finally:
        for root, dirs, _ in os.walk(base):
            for d in dirs:
                os.chmod(Path(root) / d, 0o755)
        shutil.rmtree(base, ignore_errors=True)
